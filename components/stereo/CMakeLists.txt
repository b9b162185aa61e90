# Stereo reconstruction: matching (ELAS, SGBM), calibration and rectification, the surface
# (cloud + normals), and the two components (stereo_reconstruction, stereo_camera).
# Each part is a DDS-free library in its own folder; the components are thin shells.
foreach(part matching calibration surface pipeline camera component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
