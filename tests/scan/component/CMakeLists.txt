# Topic-level tests of the scanning components: one executable per test_<name>.cpp, linking
# the component library of the same name (endoscan_scan_<name>), so each builds on its own.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
include(GoogleTest)
foreach(source ${test_sources})
  get_filename_component(name ${source} NAME_WE)
  string(REGEX REPLACE "^test_" "" component ${name})
  add_executable(scan_${component}_tests ${source})
  target_link_libraries(scan_${component}_tests PRIVATE endoscan_scan_${component}
    endoscan_test_support GTest::gtest_main endoscan_warnings)
  target_compile_definitions(scan_${component}_tests PRIVATE ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(scan_${component}_tests PROPERTIES TIMEOUT 120 LABELS scan
    DISCOVERY_TIMEOUT 60)
endforeach()
