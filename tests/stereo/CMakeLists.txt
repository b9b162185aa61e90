# Unit tests of the stereo libraries, one executable per library folder.
foreach(part matching calibration surface pipeline camera component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
