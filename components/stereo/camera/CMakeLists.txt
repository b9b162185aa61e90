# Stereo laparoscope driver: DDS-free capture library (endoscan_stereo_camera) and the
# `stereo_camera` component (endoscan_stereo_camera_component), a thin shell around it.
find_package(OpenCV REQUIRED COMPONENTS core imgproc videoio)

file(GLOB camera_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(endoscan_stereo_camera STATIC ${camera_sources})
target_include_directories(endoscan_stereo_camera PUBLIC include)
target_include_directories(endoscan_stereo_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_stereo_camera
  PUBLIC endoscan_status opencv_core opencv_imgproc opencv_videoio
  PRIVATE endoscan_warnings)

add_library(endoscan_stereo_camera_component STATIC component/stereo_camera_component.cpp)
target_include_directories(endoscan_stereo_camera_component PUBLIC component)
target_link_libraries(endoscan_stereo_camera_component
  PUBLIC endoscan_stereo_camera endoscan_core
  PRIVATE endoscan_stereo_calibration endoscan_stereo_msgs endoscan_warnings)
