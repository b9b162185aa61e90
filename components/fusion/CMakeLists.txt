# 3-D fusion: the pCLE mosaics laid onto the reconstructed surface (DDS-free library), and the
# fusion3d component, a thin shell around it.
foreach(part fusion component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
