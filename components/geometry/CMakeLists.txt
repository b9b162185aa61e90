# Eigen poses <-> ROS geometry_msgs, shared by every component that publishes or reads poses.
find_package(Eigen3 REQUIRED NO_MODULE)
add_library(endoscan_pose_msgs STATIC src/pose_msgs.cpp)
target_include_directories(endoscan_pose_msgs PUBLIC include)
target_link_libraries(endoscan_pose_msgs PUBLIC endoscan_core Eigen3::Eigen PRIVATE endoscan_warnings)
