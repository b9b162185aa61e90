file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(core_tests ${test_sources})
target_link_libraries(core_tests PRIVATE endoscan_core endoscan_test_support GTest::gtest_main
  endoscan_warnings)
target_compile_definitions(core_tests PRIVATE
  ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(core_tests PROPERTIES TIMEOUT 60)
