add_library(endoscan_cli STATIC registry.cpp topic_tools.cpp commands.cpp sim_command.cpp calibrate_command.cpp
  stereo_command.cpp evaluate_command.cpp stereo_evaluation.cpp
  calibrate_marker_command.cpp robot_session.cpp
  tracking_evaluation.cpp hand_eye_evaluation.cpp)
target_include_directories(endoscan_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_cli PUBLIC endoscan_core endoscan_demo endoscan_sim_component
  endoscan_stereo_camera_component endoscan_stereo_component endoscan_stereo_calibration
  endoscan_marker_component endoscan_marker_tracking endoscan_marker_calibration endoscan_pose_msgs CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE endoscan_warnings)

add_executable(endoscan main.cpp)
target_link_libraries(endoscan PRIVATE endoscan_cli endoscan_warnings)
