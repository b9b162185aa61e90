# The pcle_bridge component: a thin DDS shell around FrameClient.
add_library(endoscan_pcle_bridge_component STATIC pcle_bridge_component.cpp)
target_include_directories(endoscan_pcle_bridge_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_pcle_bridge_component PUBLIC endoscan_pcle_bridge endoscan_core
  PRIVATE endoscan_warnings)

# The mosaicker component: /pcle/image -> /mosaic/shift, /mosaic/image, /mosaic/info.
add_library(endoscan_pcle_mosaicker_component STATIC mosaicker_component.cpp)
target_include_directories(endoscan_pcle_mosaicker_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(OpenCV REQUIRED COMPONENTS imgcodecs)
target_link_libraries(endoscan_pcle_mosaicker_component PUBLIC endoscan_pcle_mosaic endoscan_pose_msgs endoscan_core
  PRIVATE opencv_imgcodecs endoscan_warnings)
