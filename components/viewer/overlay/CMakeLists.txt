# The AR overlay: the pCLE frame onto the marker's plane in the camera image (OpenCV homography).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(Eigen3 REQUIRED NO_MODULE)
add_library(endoscan_viewer_overlay STATIC src/ar_overlay.cpp)
target_include_directories(endoscan_viewer_overlay PUBLIC include)
target_include_directories(endoscan_viewer_overlay SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_viewer_overlay PUBLIC opencv_core opencv_imgproc Eigen3::Eigen endoscan_status
  PRIVATE endoscan_warnings)
