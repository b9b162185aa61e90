file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# The tests check the renderers against OpenCV's own camera model and blob detector.
find_package(OpenCV REQUIRED COMPONENTS calib3d features2d)
add_executable(sim_tests ${test_sources})
target_link_libraries(sim_tests PRIVATE endoscan_sim opencv_calib3d opencv_features2d
  GTest::gtest_main endoscan_warnings)
target_compile_definitions(sim_tests PRIVATE
  ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ENDOSCAN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
include(GoogleTest)
gtest_discover_tests(sim_tests PROPERTIES TIMEOUT 120 LABELS sim)
