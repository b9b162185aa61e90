# endoscan_bench_transport: publish-to-callback latency and throughput of camera images
# between two processes, per transport and QoS (see transport_bench_main.cpp).
add_executable(endoscan_bench_transport
  transport_bench_main.cpp
  bench_process.cpp
  bench_report.cpp
  bench_roles.cpp
  bench_stats.cpp)
target_link_libraries(endoscan_bench_transport PRIVATE
  endoscan_core endoscan_warnings CLI11::CLI11 nlohmann_json::nlohmann_json)

# A cheap smoke test (about 16 s): fails when the pCLE stream delivers nothing.
# tools/ is added before the top level calls enable_testing(), so tests registered in this
# directory would never reach CTest; register it at the end of the top-level directory.
if(ENDOSCAN_BUILD_TESTS)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL
    add_test NAME bench_transport_smoke COMMAND endoscan_bench_transport --quick --cases pcle)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL
    set_tests_properties bench_transport_smoke PROPERTIES TIMEOUT 60 LABELS bench)
endif()

# Simulator benchmarks (Google Benchmark): per device, and the whole world for 1 s.
find_package(benchmark REQUIRED)
foreach(area psm pcle stereo_render world)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${area}.cpp)
    add_executable(endoscan_bench_${area} bench_${area}.cpp)
    target_link_libraries(endoscan_bench_${area} PRIVATE endoscan_sim benchmark::benchmark
      endoscan_warnings)
    target_compile_definitions(endoscan_bench_${area} PRIVATE
      ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      ENDOSCAN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  endif()
endforeach()
# The world benchmark places the probe through the simulator's own scenario helpers.
target_link_libraries(endoscan_bench_world PRIVATE endoscan_sim_component)

# Stereo matching (ELAS, SGBM) on a simulator-rendered 720x576 pair and Middlebury Aloe.
if(TARGET endoscan_stereo_matching)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
  add_executable(endoscan_bench_stereo_matching bench_stereo_matching.cpp)
  target_link_libraries(endoscan_bench_stereo_matching PRIVATE endoscan_stereo_matching
    endoscan_sim opencv_imgcodecs benchmark::benchmark endoscan_warnings)
  target_compile_definitions(endoscan_bench_stereo_matching PRIVATE
    ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ENDOSCAN_OPENCV_DATA_DIR="/usr/share/doc/opencv-doc/examples/data")
endif()

# Marker tracking (detection + identification + PnP, Lucas-Kanade tracking, stereo
# refinement) against cv::SimpleBlobDetector, on simulator-rendered 720x576 frames.
if(TARGET endoscan_marker_tracking)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d calib3d)
  add_executable(endoscan_bench_marker_tracking bench_marker_tracking.cpp)
  target_link_libraries(endoscan_bench_marker_tracking PRIVATE endoscan_marker_tracking
    endoscan_sim endoscan_sim_component opencv_features2d benchmark::benchmark
    endoscan_warnings)
  target_compile_definitions(endoscan_bench_marker_tracking PRIVATE
    ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# pCLE mosaicking: per-frame cost of core removal, registration, blending and the whole
# Mosaicker, beside a naive integer-pixel matchTemplate of the raw frame (PyFibreBundle-like).
if(TARGET endoscan_pcle_mosaic)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
  add_executable(endoscan_bench_pcle_mosaic bench_pcle_mosaic.cpp)
  target_link_libraries(endoscan_bench_pcle_mosaic PRIVATE endoscan_pcle_mosaic endoscan_sim
    opencv_imgcodecs benchmark::benchmark endoscan_warnings)
  target_compile_definitions(endoscan_bench_pcle_mosaic PRIVATE
    ENDOSCAN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
endif()

# 3-D fusion: a 2048 px mosaic laid onto the surface, from scratch and after it grew.
if(TARGET endoscan_fusion)
  add_executable(endoscan_bench_fusion bench_fusion.cpp)
  target_link_libraries(endoscan_bench_fusion PRIVATE endoscan_fusion endoscan_sim benchmark::benchmark
    endoscan_warnings)
endif()
