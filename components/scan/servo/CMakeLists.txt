# Visual servoing (DDS-free, Eigen only): the paper's command T_B^E* from the filtered probe
# pose (VS), the kinematics-only command for comparison (KM), and the follower that turns a
# planned trajectory into the desired pose at time t (lerp + slerp between waypoints).
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(endoscan_servo STATIC
  src/camera_correction.cpp
  src/pose_interpolation.cpp
  src/servo_checks.cpp
  src/servo_law.cpp
  src/servo_transforms.cpp
  src/timed_path.cpp
  src/waypoint_follower.cpp)
target_include_directories(endoscan_servo PUBLIC include PRIVATE src)
target_link_libraries(endoscan_servo
  PUBLIC Eigen3::Eigen endoscan_status
  PRIVATE endoscan_scan_checks
  PRIVATE endoscan_warnings)
