# The fusion3d component: a thin DDS shell around endoscan_fusion.
add_library(endoscan_fusion3d_component STATIC fusion3d_component.cpp)
target_include_directories(endoscan_fusion3d_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_fusion3d_component
  PUBLIC endoscan_fusion endoscan_core endoscan_pose_msgs endoscan_stereo_msgs
  PRIVATE endoscan_warnings)
