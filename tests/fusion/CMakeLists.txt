# Unit tests of endoscan_fusion: the geometry of laying a mosaic onto the simulator's surface,
# the per-pixel cache as a mosaic grows, bad input, and the PLY/PCD files read back by PCL.
find_package(PCL 1.12 REQUIRED COMPONENTS common io)
add_executable(fusion_tests test_mosaic_fusion.cpp test_cloud_files.cpp)
target_include_directories(fusion_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(fusion_tests PRIVATE endoscan_fusion endoscan_sim ${PCL_LIBRARIES} GTest::gtest_main
  endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(fusion_tests PROPERTIES TIMEOUT 60 LABELS fusion)
