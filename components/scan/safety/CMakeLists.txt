# The safety supervisor (DDS-free, Eigen only): every servo_cp command passes through it on
# its way from the visual servo to the PSM. Bounded steps, a workspace box, a penetration
# limit along the surface normal, a watchdog on its inputs, /safety/stop and the PSM's state.
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(endoscan_safety STATIC
  src/motion_limiter.cpp
  src/safety_decision.cpp
  src/safety_options.cpp
  src/safety_supervisor.cpp)
target_include_directories(endoscan_safety PUBLIC include PRIVATE src)
target_link_libraries(endoscan_safety
  PUBLIC Eigen3::Eigen endoscan_status
  PRIVATE endoscan_scan_checks
  PRIVATE endoscan_warnings)
