# Scan trajectories (DDS-free, Eigen only): the start pose normal to the reconstructed surface
# at a target (3D point or camera ray), the global trajectory from standby (lerp + slerp), the
# local raster and Archimedean spiral of the paper on the tangent plane, and their coverage.
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(endoscan_trajectory STATIC
  src/coverage.cpp
  src/global_trajectory.cpp
  src/local_trajectory.cpp
  src/start_pose.cpp
  src/surface_patch.cpp
  src/waypoint.cpp)
target_include_directories(endoscan_trajectory PUBLIC include PRIVATE src)
target_link_libraries(endoscan_trajectory
  PUBLIC Eigen3::Eigen endoscan_status
  PRIVATE endoscan_scan_checks
  PRIVATE endoscan_warnings)
