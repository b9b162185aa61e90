# The probe marker: its model (the shared YAML geometry), the tracker (blobs, identification,
# Lucas-Kanade, EPnP), the calibrations (hand-eye, probe tip) and the marker_tracker component.
# Each part is a DDS-free library in its own folder; the component is a thin shell.
foreach(part model tracking calibration component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
