file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(APPEND test_sources ${CMAKE_CURRENT_SOURCE_DIR}/video_fixtures.cpp)
find_package(OpenCV REQUIRED COMPONENTS imgcodecs)
add_executable(stereo_camera_tests ${test_sources})
target_link_libraries(stereo_camera_tests PRIVATE endoscan_stereo_camera opencv_imgcodecs
  GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(stereo_camera_tests PROPERTIES TIMEOUT 120 LABELS stereo)
