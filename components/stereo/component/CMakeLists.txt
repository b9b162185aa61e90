# The stereo messages (images, camera_info, the surface cloud) <-> OpenCV and our types,
# shared by both stereo components; and the stereo_reconstruction component, a thin DDS
# shell around StereoReconstructor.
add_library(endoscan_stereo_msgs STATIC ros_image.cpp surface_msgs.cpp)
target_include_directories(endoscan_stereo_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_stereo_msgs
  PUBLIC endoscan_core endoscan_stereo_calibration endoscan_stereo_surface
  PRIVATE endoscan_warnings)

add_library(endoscan_stereo_component STATIC stereo_reconstruction.cpp)
target_include_directories(endoscan_stereo_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_stereo_component
  PUBLIC endoscan_stereo_pipeline endoscan_stereo_msgs endoscan_core
  PRIVATE endoscan_warnings)
