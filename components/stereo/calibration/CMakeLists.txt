# Zhang stereo calibration, the camera_calibration YAML files and rectification.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(yaml-cpp REQUIRED)

add_library(endoscan_stereo_calibration STATIC
  src/camera_calibration_yaml.cpp
  src/stereo_calibrator.cpp
  src/stereo_rectifier.cpp)
target_include_directories(endoscan_stereo_calibration PUBLIC include)
target_include_directories(endoscan_stereo_calibration SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_stereo_calibration
  PUBLIC opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d endoscan_status
  PRIVATE yaml-cpp endoscan_warnings)
