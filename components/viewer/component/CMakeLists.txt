# The viewer component: a thin DDS shell around the web server and the AR overlay.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(endoscan_viewer_component STATIC viewer_component.cpp)
target_include_directories(endoscan_viewer_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(endoscan_viewer_component PRIVATE ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(endoscan_viewer_component
  PUBLIC endoscan_viewer_server endoscan_viewer_overlay endoscan_core endoscan_pose_msgs endoscan_stereo_msgs
         opencv_imgcodecs nlohmann_json::nlohmann_json
  PRIVATE endoscan_warnings)
