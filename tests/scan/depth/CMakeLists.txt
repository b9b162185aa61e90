# Unit tests of endoscan_depth_servo on the simulated endomicroscope: frame quality against
# the true tip-to-surface distance, the closed loop along a line on the rippled kidney
# phantom (contact found, held, re-found after a drop), no surface, bad input.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(scan_depth_tests ${test_sources})
target_link_libraries(scan_depth_tests PRIVATE endoscan_depth_servo endoscan_sim GTest::gtest_main
  endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(scan_depth_tests PROPERTIES TIMEOUT 120 LABELS scan)
