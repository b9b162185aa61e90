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
