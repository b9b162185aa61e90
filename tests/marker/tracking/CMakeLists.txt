file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(marker_tracking_tests ${test_sources})
# Renders come from the simulator; its exact camera_info is the calibration.
target_link_libraries(marker_tracking_tests PRIVATE endoscan_marker_tracking endoscan_sim
  endoscan_sim_component GTest::gtest_main endoscan_warnings)
target_compile_definitions(marker_tracking_tests PRIVATE ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(marker_tracking_tests PROPERTIES TIMEOUT 120 LABELS marker)
