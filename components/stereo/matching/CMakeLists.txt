# Stereo matching: ELAS (Geiger, Roser, Urtasun, ACCV 2010), implemented from the paper, and
# OpenCV's semi-global matcher behind the same interface.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
find_package(Threads REQUIRED)

add_library(endoscan_stereo_matching STATIC
  src/descriptor_image.cpp
  src/disparity_grid.cpp
  src/disparity_matcher.cpp
  src/dense_matcher.cpp
  src/elas.cpp
  src/elas_parameters.cpp
  src/plane_triangulation.cpp
  src/post_processor.cpp
  src/sgbm_matcher.cpp
  src/support_point_filter.cpp
  src/support_point_matcher.cpp)
target_include_directories(endoscan_stereo_matching PUBLIC include)
target_include_directories(endoscan_stereo_matching SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoscan_stereo_matching
  PUBLIC opencv_core opencv_imgproc opencv_calib3d endoscan_status Threads::Threads
  PRIVATE endoscan_warnings)
