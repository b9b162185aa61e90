# The command-line tools' DDS-free parts (fits, file formats), without a running graph.
add_executable(tools_probe_rotation_tests test_probe_rotation.cpp test_scan_evaluation.cpp)
target_link_libraries(tools_probe_rotation_tests PRIVATE endoscan_cli GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(tools_probe_rotation_tests PROPERTIES TIMEOUT 30 LABELS tools)

# CI's tidy step, in a throwaway git repository (no clang-tidy run: it is stubbed).
add_test(NAME TidyScript.ChangedModeSucceedsWhenNothingChangedAndFailsOnAFinding
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_tidy_changed.sh
                 ${PROJECT_SOURCE_DIR}/tools/tidy.sh)
set_tests_properties(TidyScript.ChangedModeSucceedsWhenNothingChangedAndFailsOnAFinding
                     PROPERTIES TIMEOUT 30 LABELS tools)
