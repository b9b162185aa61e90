find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
add_library(endoscan_test_support STATIC child_process.cpp launch_file.cpp pcle_sequence.cpp)
target_include_directories(endoscan_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoscan_test_support PUBLIC opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE yaml-cpp endoscan_warnings)
