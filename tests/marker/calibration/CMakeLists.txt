# Unit tests of endoscan_marker_calibration: hand-eye and pivot on synthetic poses (exact and
# noisy, degenerate sets rejected), pose sets, the config/calib/ YAML files and pose errors.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(marker_calibration_tests ${test_sources})
target_link_libraries(marker_calibration_tests PRIVATE endoscan_marker_calibration
  GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(marker_calibration_tests PROPERTIES TIMEOUT 120 LABELS marker)
