# Unit tests of endoscan_trajectory: the paper's spiral and raster checked numerically, their
# coverage (and a spacing that leaves gaps), start poses on noisy synthetic planes and spheres,
# camera rays, the global trajectory's lerp + slerp, and rejected options.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(scan_trajectory_tests ${test_sources})
target_link_libraries(scan_trajectory_tests PRIVATE endoscan_trajectory
  GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(scan_trajectory_tests PROPERTIES TIMEOUT 60 LABELS scan)
