# pCLE mosaicking (DDS-free): honeycomb removal, NCC frame registration with sub-pixel
# refinement, drift correction against earlier keyframes and a feathered growing canvas.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_library(endoscan_pcle_mosaic STATIC
  src/core_remover.cpp
  src/drift_corrector.cpp
  src/frame_registrar.cpp
  src/mosaic_canvas.cpp
  src/mosaicker.cpp)
target_include_directories(endoscan_pcle_mosaic PUBLIC include PRIVATE src)
target_include_directories(endoscan_pcle_mosaic SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_pcle_mosaic
  PUBLIC opencv_core opencv_imgproc endoscan_status
  PRIVATE endoscan_warnings)
