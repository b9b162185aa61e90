# Mosaic pixels -> points on the surface (PCL's k-d tree for the nearest surface samples),
# the fused cloud's PLY and PCD files.
find_package(OpenCV REQUIRED COMPONENTS core)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS common search kdtree)

add_library(endoscan_fusion STATIC
  src/cloud_files.cpp
  src/mosaic_fusion.cpp
  src/surface_index.cpp)
target_include_directories(endoscan_fusion PUBLIC include)
target_include_directories(endoscan_fusion SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS} PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(endoscan_fusion
  PUBLIC opencv_core Eigen3::Eigen endoscan_status
  PRIVATE ${PCL_LIBRARIES} endoscan_warnings)
