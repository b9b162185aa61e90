# Unit tests of the viewer's web server over loopback: files, the WebSocket both ways, a slow
# browser, garbage and a browser that goes away.
find_package(Boost 1.74 REQUIRED COMPONENTS system)
add_executable(viewer_server_tests test_web_server.cpp)
target_link_libraries(viewer_server_tests PRIVATE endoscan_viewer_server Boost::system GTest::gtest_main
  endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(viewer_server_tests PROPERTIES TIMEOUT 60 LABELS viewer)

add_executable(viewer_overlay_tests test_ar_overlay.cpp)
target_link_libraries(viewer_overlay_tests PRIVATE endoscan_viewer_overlay GTest::gtest_main endoscan_warnings)
gtest_discover_tests(viewer_overlay_tests PROPERTIES TIMEOUT 30 LABELS viewer)

# The page in Debian's chromium against the running one-box system (about 1.5 min): by itself,
# and not under ASan (the whole system at a tenth of real time), like the one-box scan.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  add_test(NAME ViewerBrowser.ThePageShowsLiveDataAndAClickStartsAScan
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer_test.mjs
                   --exe $<TARGET_FILE:endoscan> --source ${PROJECT_SOURCE_DIR}
                   --artifacts ${CMAKE_BINARY_DIR}/test-artifacts)
  set_tests_properties(ViewerBrowser.ThePageShowsLiveDataAndAClickStartsAScan
                       PROPERTIES TIMEOUT 400 LABELS whole_system RUN_SERIAL TRUE)
endif()
