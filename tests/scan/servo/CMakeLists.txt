# Unit tests of endoscan_servo: a closed loop on a synthetic robot with a kinematic error (VS
# against KM, the paper's Table II in miniature), the formula's identities, VS = KM with a
# perfect calibration, the gain, the waypoint follower's timing and interpolation, bad input.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(scan_servo_tests ${test_sources})
target_link_libraries(scan_servo_tests PRIVATE endoscan_servo GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(scan_servo_tests PROPERTIES TIMEOUT 60 LABELS scan)
