# Unit and accuracy tests of endoscan_pose_filter: a simulated raster on a tilted plane with
# known truth and seeded noise (camera 25 Hz, pCLE 80 Hz with drift), fusion modes compared,
# late and too-late measurements, the Euler wrap, bad options and bad measurements.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(scan_pose_filter_tests ${test_sources})
target_link_libraries(scan_pose_filter_tests PRIVATE endoscan_pose_filter
  GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(scan_pose_filter_tests PROPERTIES TIMEOUT 60 LABELS scan)
