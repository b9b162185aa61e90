# First users of the node layer; to be removed once real components exist.
add_library(endoscan_demo STATIC talker.cpp listener.cpp)
target_include_directories(endoscan_demo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(endoscan_demo PUBLIC endoscan_core PRIVATE endoscan_warnings)
