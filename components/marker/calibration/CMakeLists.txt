# Marker calibrations: hand-eye (Tsai-Lenz, eye-to-hand), pivot (probe tip), the pose sets the
# calibration commands drive the robot through, the config/calib/ YAML files and pose errors.
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
find_package(yaml-cpp REQUIRED)

add_library(endoscan_marker_calibration STATIC
  src/calibration_yaml.cpp
  src/hand_eye.cpp
  src/pivot.cpp
  src/pose_errors.cpp
  src/pose_set.cpp
  src/rotation_checks.cpp)
target_include_directories(endoscan_marker_calibration PUBLIC include PRIVATE src)
target_include_directories(endoscan_marker_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_marker_calibration
  PUBLIC Eigen3::Eigen endoscan_status
  PRIVATE opencv_core opencv_calib3d yaml-cpp endoscan_warnings)
