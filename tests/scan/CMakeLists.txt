# Unit tests of the scanning libraries, one executable per library folder.
foreach(part pose_filter trajectory safety servo depth executive component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
