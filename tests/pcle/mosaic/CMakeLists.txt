# Unit and accuracy tests of endoscan_pcle_mosaic: known-truth raster and spiral sequences cut
# from the real tissue-paper image with the simulator's fixed honeycomb and noise; bad input.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(pcle_mosaic_tests ${test_sources})
target_link_libraries(pcle_mosaic_tests PRIVATE endoscan_pcle_mosaic endoscan_sim endoscan_test_support
  opencv_imgcodecs GTest::gtest_main endoscan_warnings)
target_compile_definitions(pcle_mosaic_tests PRIVATE
  ENDOSCAN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
include(GoogleTest)
gtest_discover_tests(pcle_mosaic_tests PROPERTIES TIMEOUT 120 LABELS pcle)
