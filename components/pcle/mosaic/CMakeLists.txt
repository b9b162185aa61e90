# pCLE mosaicking (DDS-free): honeycomb removal, NCC frame registration with sub-pixel
# refinement, drift correction against earlier keyframes, a feathered growing canvas, and the
# camera's track that places frames across gaps registration cannot bridge.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(Eigen3 REQUIRED NO_MODULE)

add_library(endoscan_pcle_mosaic STATIC
  src/core_remover.cpp
  src/drift_corrector.cpp
  src/frame_registrar.cpp
  src/gap_bridge.cpp
  src/mosaic_canvas.cpp
  src/mosaicker.cpp)
target_include_directories(endoscan_pcle_mosaic PUBLIC include PRIVATE src)
target_include_directories(endoscan_pcle_mosaic SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_pcle_mosaic
  PUBLIC opencv_core opencv_imgproc Eigen3::Eigen endoscan_status
  PRIVATE endoscan_warnings)
