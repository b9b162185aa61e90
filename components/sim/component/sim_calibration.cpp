#include "sim_calibration.hpp"

namespace endoscan::sim {
namespace {

stereo::CameraCalibration from_info(const CameraInfo& info, const std::string& name) {
  stereo::CameraInfoArrays arrays;
  arrays.width_px = static_cast<int>(info.width);
  arrays.height_px = static_cast<int>(info.height);
  arrays.distortion_model = info.distortion_model;
  arrays.d = info.d;
  arrays.k = info.k;
  arrays.r = info.r;
  arrays.p = info.p;
  return stereo::from_camera_info_arrays(arrays, name);
}

}  // namespace

stereo::StereoCalibration exact_calibration(const StereoCamera& camera) {
  stereo::StereoCalibration calibration;
  calibration.left = from_info(camera.left_info, "left");
  calibration.right = from_info(camera.right_info, "right");
  calibration.T_right_left_m = cv::Vec3d(-camera.baseline_m, 0.0, 0.0);
  return calibration;
}

}  // namespace endoscan::sim
