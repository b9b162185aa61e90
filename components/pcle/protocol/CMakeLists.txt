# The frame server's wire framing (encoder and resynchronising decoder), DDS-free, shared by
# the simulator's frame server and pcle_bridge so neither links the other.
find_package(OpenCV REQUIRED COMPONENTS core)
add_library(endoscan_pcle_protocol STATIC src/frame_protocol.cpp)
target_include_directories(endoscan_pcle_protocol PUBLIC include)
target_include_directories(endoscan_pcle_protocol SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_pcle_protocol PUBLIC opencv_core PRIVATE endoscan_warnings)
