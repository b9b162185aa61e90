# Raw pair -> rectified pair -> disparity -> surface, as one reusable class (the component,
# `endoscan stereo` and `endoscan evaluate stereo` all run it), and a check that a pair
# given as rectified really is.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d features2d)

add_library(endoscan_stereo_pipeline STATIC
  src/stereo_reconstructor.cpp
  src/rectification_check.cpp)
target_include_directories(endoscan_stereo_pipeline PUBLIC include)
target_link_libraries(endoscan_stereo_pipeline
  PUBLIC endoscan_stereo_matching endoscan_stereo_calibration endoscan_stereo_surface
  PRIVATE opencv_features2d endoscan_warnings)
