# Option and input checks shared by the scanning libraries (range checks whose messages name
# the field, rigid-pose checks, message formatting), so each library does not carry a copy.
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(endoscan_scan_checks STATIC src/checks.cpp)
target_include_directories(endoscan_scan_checks PUBLIC include)
target_link_libraries(endoscan_scan_checks
  PUBLIC Eigen3::Eigen endoscan_status
  PRIVATE endoscan_warnings)
