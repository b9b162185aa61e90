# Unit tests of endoscan_stereo_calibration: YAML files, Zhang calibration on OpenCV's sample
# pairs and on simulator-rendered boards (ground truth), outliers and rectification.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(stereo_calibration_tests ${test_sources})
target_link_libraries(stereo_calibration_tests PRIVATE endoscan_stereo_calibration endoscan_sim endoscan_sim_component
  GTest::gtest_main endoscan_warnings)
target_compile_definitions(stereo_calibration_tests PRIVATE
  OPENCV_SAMPLE_DATA_DIR="/usr/share/doc/opencv-doc/examples/data")
include(GoogleTest)
# Rendering the simulated board set takes about 80 s on the first test under ASan with two
# tests at once; the rest reuse it.
gtest_discover_tests(stereo_calibration_tests PROPERTIES TIMEOUT 300 LABELS stereo)
