# Depth servo from pCLE image quality (DDS-free, OpenCV core + imgproc): the per-frame
# quality (brightness and texture contrast inside the bundle disc) and the servo that keeps
# the contact probe touching the tissue with a light indentation along z_D.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_library(endoscan_depth_servo STATIC
  src/depth_servo.cpp
  src/depth_servo_options.cpp
  src/frame_quality.cpp)
target_include_directories(endoscan_depth_servo PUBLIC include PRIVATE src)
target_include_directories(endoscan_depth_servo SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_depth_servo
  PUBLIC opencv_core opencv_imgproc endoscan_status
  PRIVATE endoscan_warnings)
