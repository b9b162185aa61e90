# FrameClient: the DDS-free TCP client of the endomicroscope frame server (decode, count,
# reconnect with backoff) that the pcle_bridge component wraps.
find_package(Threads REQUIRED)
add_library(endoscan_pcle_bridge STATIC src/frame_client.cpp)
target_include_directories(endoscan_pcle_bridge PUBLIC include)
target_link_libraries(endoscan_pcle_bridge PUBLIC endoscan_pcle_protocol endoscan_status Threads::Threads
  PRIVATE endoscan_warnings)
