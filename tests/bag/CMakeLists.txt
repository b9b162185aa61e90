# The MCAP writer and reader (unit tests and the byte-level conformance test), the recorder
# and player over DDS, and the files read by the reference reader (npm @mcap/core).
add_executable(mcap_tests test_mcap_writer.cpp test_mcap_reader.cpp test_bag_info.cpp)
target_link_libraries(mcap_tests PRIVATE endoscan_mcap GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(mcap_tests PROPERTIES TIMEOUT 60 LABELS bag)

# Recorder and player processes against this one, over shared memory and UDP; the files read
# by the reference reader (node + web/node_modules, installed by tools/setup.sh).
find_program(NODE_EXECUTABLE node)
add_executable(bag_integration_tests test_recording.cpp)
target_link_libraries(bag_integration_tests PRIVATE endoscan_core endoscan_mcap endoscan_test_support
  nlohmann_json::nlohmann_json GTest::gtest_main endoscan_warnings)
target_compile_definitions(bag_integration_tests PRIVATE
  ENDOSCAN_EXE="$<TARGET_FILE:endoscan>"
  NODE_EXE="${NODE_EXECUTABLE}"
  ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bag_integration_tests endoscan)
gtest_discover_tests(bag_integration_tests PROPERTIES TIMEOUT 120 LABELS integration)

# A scan recorded live on the one-box system and replayed into a mosaicker (about 2 min): by
# itself, and not under ASan (whole_system), like the other whole-system tests.
find_package(yaml-cpp REQUIRED)
add_executable(replay_tests test_replay_mosaic.cpp)
target_link_libraries(replay_tests PRIVATE endoscan_core endoscan_test_support yaml-cpp GTest::gtest_main endoscan_warnings)
target_compile_definitions(replay_tests PRIVATE
  ENDOSCAN_EXE="$<TARGET_FILE:endoscan>"
  ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(replay_tests endoscan)
gtest_discover_tests(replay_tests PROPERTIES TIMEOUT 600 LABELS whole_system RUN_SERIAL TRUE)
