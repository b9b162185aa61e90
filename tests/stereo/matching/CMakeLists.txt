# Unit tests of the stereo matching library (ELAS, SGBM) on synthetic pairs with exact truth,
# the Middlebury Aloe pair (OpenCV's sample data) and a simulator-rendered laparoscope pair.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(APPEND test_sources ${CMAKE_CURRENT_SOURCE_DIR}/stereo_test_data.cpp)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
add_executable(stereo_matching_tests ${test_sources})
target_link_libraries(stereo_matching_tests PRIVATE endoscan_stereo_matching endoscan_sim
  opencv_imgcodecs GTest::gtest_main endoscan_warnings)
target_compile_definitions(stereo_matching_tests PRIVATE
  ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ENDOSCAN_OPENCV_DATA_DIR="/usr/share/doc/opencv-doc/examples/data")
include(GoogleTest)
gtest_discover_tests(stereo_matching_tests PROPERTIES TIMEOUT 120 LABELS stereo)
