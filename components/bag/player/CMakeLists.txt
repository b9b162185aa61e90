# The player behind `endoscan play`: an MCAP recording republished with its timing.
add_library(endoscan_bag_player STATIC bag_player.cpp)
target_include_directories(endoscan_bag_player PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_bag_player PUBLIC endoscan_bag_ros PRIVATE endoscan_warnings)
