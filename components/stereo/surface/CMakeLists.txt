# The surface: disparity -> points in the left rectified camera frame, normals by
# tangent-plane fitting (PCL NormalEstimation), PLY export, depth error against a truth.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
find_package(PCL 1.12 REQUIRED COMPONENTS common search kdtree features)

add_library(endoscan_stereo_surface STATIC
  src/surface_builder.cpp
  src/ply_writer.cpp
  src/depth_error.cpp)
target_include_directories(endoscan_stereo_surface PUBLIC include)
target_include_directories(endoscan_stereo_surface SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS}
  PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(endoscan_stereo_surface
  PUBLIC ${OpenCV_LIBS} endoscan_status
  PRIVATE ${PCL_LIBRARIES} endoscan_warnings)
