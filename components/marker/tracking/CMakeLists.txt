# The marker tracker's algorithm (DDS-free): dot detection, pattern identification,
# Lucas-Kanade tracking, EPnP pose with checks and covariance, optional stereo refinement.
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc video calib3d)

add_library(endoscan_marker_tracking STATIC
  src/dot_detector.cpp
  src/pattern_identifier.cpp
  src/dot_tracker.cpp
  src/pose_estimator.cpp
  src/stereo_refiner.cpp
  src/tracker_options.cpp
  src/marker_tracker.cpp)
target_include_directories(endoscan_marker_tracking PUBLIC include)
target_include_directories(endoscan_marker_tracking SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_marker_tracking
  PUBLIC endoscan_marker_model endoscan_stereo_calibration
         opencv_core opencv_imgproc opencv_video opencv_calib3d Eigen3::Eigen
  PRIVATE endoscan_warnings)
