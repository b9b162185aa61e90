# The endomicroscope (pCLE) side: the frame-server wire protocol (shared with the sim), the
# TCP bridge client, the mosaicking library and their components. Each part is a DDS-free
# library in its own folder; the component is a thin shell.
foreach(part protocol bridge mosaic component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
