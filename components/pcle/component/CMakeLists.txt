# The pcle_bridge component: a thin DDS shell around FrameClient.
add_library(endoscan_pcle_bridge_component STATIC pcle_bridge_component.cpp)
target_include_directories(endoscan_pcle_bridge_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_pcle_bridge_component PUBLIC endoscan_pcle_bridge endoscan_core
  PRIVATE endoscan_warnings)
