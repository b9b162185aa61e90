# The probe pose filter (DDS-free): the paper's 12-state constant-velocity Kalman filter fusing
# the camera pose (6 DoF) and the pCLE mosaic position (2 DoF, in-plane), with timestamp-ordered
# replay of late measurements and predict-only queries for publishing between measurements.
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(endoscan_pose_filter STATIC
  src/euler_angles.cpp
  src/kalman_model.cpp
  src/kalman_pose_filter.cpp
  src/pose_filter_options.cpp)
target_include_directories(endoscan_pose_filter PUBLIC include PRIVATE src)
target_link_libraries(endoscan_pose_filter
  PUBLIC Eigen3::Eigen endoscan_status
  PRIVATE endoscan_warnings)
