# Unit tests of the marker libraries, one executable per library folder.
foreach(part model tracking calibration component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
