# The MCAP writer and reader (unit tests and the byte-level conformance test), the recorder
# and player over DDS, and the files read by the reference reader (npm @mcap/core).
add_executable(mcap_tests test_mcap_writer.cpp test_mcap_reader.cpp test_bag_info.cpp)
target_link_libraries(mcap_tests PRIVATE endoscan_mcap GTest::gtest_main endoscan_warnings)
include(GoogleTest)
gtest_discover_tests(mcap_tests PROPERTIES TIMEOUT 60 LABELS bag)
