# Autonomous scanning on the host PC: the Kalman pose filter, the trajectory planner, the
# safety supervisor and visual servo, the scan executive, and their components. Each part is
# a DDS-free library in its own folder; the components are thin shells.
foreach(part checks pose_filter trajectory safety servo depth executive component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
