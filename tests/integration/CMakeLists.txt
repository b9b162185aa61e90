add_executable(wire_peer wire_peer.cpp)
target_link_libraries(wire_peer PRIVATE endoscan_core endoscan_warnings)
add_executable(link_probe link_probe.cpp)
target_link_libraries(link_probe PRIVATE endoscan_core nlohmann_json::nlohmann_json endoscan_warnings)

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(integration_tests ${test_sources} virtual_lan.cpp)
find_package(OpenCV REQUIRED COMPONENTS imgcodecs videoio)
target_link_libraries(integration_tests PRIVATE endoscan_core endoscan_sim opencv_imgcodecs opencv_videoio endoscan_test_support
  endoscan_stereo_component endoscan_sim_component endoscan_marker_calibration endoscan_pose_msgs endoscan_pcle_mosaic endoscan_pcle_mosaicker_component
  endoscan_fusion3d_component
  GTest::gtest_main endoscan_warnings)
target_compile_definitions(integration_tests PRIVATE
  ENDOSCAN_EXE="$<TARGET_FILE:endoscan>"
  WIRE_PEER_EXE="$<TARGET_FILE:wire_peer>"
  LINK_PROBE_EXE="$<TARGET_FILE:link_probe>"
  LOSSY_WIRE_EXE="$<TARGET_FILE:lossy_wire>"
  TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ENDOSCAN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
add_dependencies(integration_tests endoscan wire_peer link_probe lossy_wire)
include(GoogleTest)
# The transport round trips move 1.2 MB frames over shared memory alone; beside the stereo
# tests' simulators under ASan they miss their 20 s (they pass in about 1 s alone), so they
# run by themselves.
gtest_discover_tests(integration_tests TEST_FILTER "-Transports/*:CalibrateMarkerCli.*:OneBoxScan.*:EvaluateServoCli.*:EvaluatePatternsCli.*:EvaluateMosaicAccuracyCli.*:VirtualLanTest.*"
  PROPERTIES TIMEOUT 90 LABELS integration)
# The whole system scanning on the sim, faults injected one after the other: about a minute.
# Not under ASan (the asan test preset leaves out whole_system): there the sim and six
# processes crawl at a tenth of real time and the approach alone outlasts the test's bounds;
# each component it starts has its own topic tests under ASan.
gtest_discover_tests(integration_tests TEST_FILTER "OneBoxScan.*"
  PROPERTIES TIMEOUT 400 LABELS whole_system)
# The robot calibrations move the simulated arm through two pose sets, and the servo
# evaluation renders and tracks every camera frame of its trials: 5 and 2 minutes under
# ASan, a third of that job's test time, so the asan test preset leaves out
# long_evaluation; their libraries and components have their own ASan tests.
gtest_discover_tests(integration_tests TEST_FILTER "CalibrateMarkerCli.*:EvaluateServoCli.*"
  PROPERTIES TIMEOUT 400 LABELS long_evaluation)
# Both scan patterns through the whole system against the coverage target (about 140 s): by
# itself, since six processes and the sim beside another test's fall behind real time, and
# not under ASan, like the other evaluations.
gtest_discover_tests(integration_tests TEST_FILTER "EvaluatePatternsCli.*"
  PROPERTIES TIMEOUT 400 LABELS long_evaluation RUN_SERIAL TRUE)
# Three raster scans of the grid phantom against the grid target (about 5-6 min), by itself,
# and not under ASan, like the other evaluations.
gtest_discover_tests(integration_tests TEST_FILTER "EvaluateMosaicAccuracyCli.*"
  PROPERTIES TIMEOUT 900 LABELS long_evaluation RUN_SERIAL TRUE)
gtest_discover_tests(integration_tests TEST_FILTER "Transports/*"
  PROPERTIES TIMEOUT 90 LABELS integration RUN_SERIAL TRUE)
# The two-machine deployment on a virtual LAN (network namespaces, UDP only): a short scan over a
# clean link and over one with 2 % loss and 2 ms delay each way, about 3 min; by itself, since
# its eleven processes and the wire beside another test's fall behind real time, and not under
# ASan (whole_system), like the one-box scan. It bounds itself at 300 s, below the TIMEOUT, so
# that it always removes its namespaces; without root it is skipped.
gtest_discover_tests(integration_tests TEST_FILTER "VirtualLanTest.*"
  PROPERTIES TIMEOUT 330 LABELS whole_system RUN_SERIAL TRUE)
