# Unit tests of the pCLE libraries, one executable per library folder.
foreach(part bridge mosaic component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
