# Recording and replay: the MCAP writer and reader (DDS-free library), the recorder component
# and the player that `endoscan record` and `endoscan play` run.
foreach(part mcap recorder player)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
