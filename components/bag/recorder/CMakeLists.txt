# The recorder component (any topics -> MCAP, ROS 2 profile) and the offered-QoS YAML that
# recorder and player share.
add_library(endoscan_bag_ros STATIC offered_qos.cpp recorder_component.cpp)
target_include_directories(endoscan_bag_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_bag_ros PUBLIC endoscan_core endoscan_mcap PRIVATE endoscan_warnings)
