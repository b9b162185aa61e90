# The simulated twin: DDS-free world, devices and error models (endoscan_sim), and the
# component that publishes them (endoscan_sim_component).
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

file(GLOB sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

add_library(endoscan_sim STATIC ${sim_sources})
target_include_directories(endoscan_sim PUBLIC include)
target_link_libraries(endoscan_sim PUBLIC endoscan_marker_model endoscan_pcle_protocol Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads
  PRIVATE endoscan_warnings)
target_include_directories(endoscan_sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
find_package(yaml-cpp REQUIRED)
target_link_libraries(endoscan_sim PUBLIC yaml-cpp)

# The DDS shell: the `sim` component and its scenario declarations.
add_library(endoscan_sim_component STATIC
  component/scenario.cpp
  component/ros_conversions.cpp
  component/sim_calibration.cpp
  component/sim_component.cpp
  component/snapshot.cpp)
target_include_directories(endoscan_sim_component PUBLIC component)
target_link_libraries(endoscan_sim_component PUBLIC endoscan_sim endoscan_core
  endoscan_stereo_calibration
  PRIVATE endoscan_warnings)
target_compile_definitions(endoscan_sim_component PRIVATE
  ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
