# Unit tests of endoscan_safety: every fault injected (oversized steps, outside the box, below
# the penetration limit on a tilted surface, stale inputs, /safety/stop, the PSM's states, NaN
# commands, bad options) and 10 000 seeded random commands that never break a limit.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(scan_safety_tests ${test_sources})
target_link_libraries(scan_safety_tests PRIVATE endoscan_safety
  GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(scan_safety_tests PROPERTIES TIMEOUT 60 LABELS scan)
