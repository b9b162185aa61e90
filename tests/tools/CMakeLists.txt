# The command-line tools' DDS-free parts (fits, file formats), without a running graph.
add_executable(tools_probe_rotation_tests test_probe_rotation.cpp test_scan_evaluation.cpp)
target_link_libraries(tools_probe_rotation_tests PRIVATE endoscan_cli GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(tools_probe_rotation_tests PROPERTIES TIMEOUT 30 LABELS tools)
