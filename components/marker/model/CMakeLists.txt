# The dot marker's geometry, read from config/marker/*.yaml (shared by sim and tracker).
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
add_library(endoscan_marker_model STATIC src/marker.cpp)
target_include_directories(endoscan_marker_model PUBLIC include)
target_link_libraries(endoscan_marker_model PUBLIC Eigen3::Eigen PRIVATE yaml-cpp endoscan_warnings)
