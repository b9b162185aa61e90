#include "endoscan/stereo/stereo_reconstructor.hpp"

#include <chrono>

namespace endoscan::stereo {
namespace {

/// Points and normals rotated into the left camera frame.
void rotate_cloud(const cv::Matx33d& rotation, SurfaceCloud* cloud) {
  if (rotation == cv::Matx33d::eye()) return;
  for (SurfacePoint& p : cloud->points) {
    const cv::Vec3d point = rotation * cv::Vec3d(p.x, p.y, p.z);
    const cv::Vec3d normal = rotation * cv::Vec3d(p.normal_x, p.normal_y, p.normal_z);
    p.x = static_cast<float>(point[0]);
    p.y = static_cast<float>(point[1]);
    p.z = static_cast<float>(point[2]);
    p.normal_x = static_cast<float>(normal[0]);
    p.normal_y = static_cast<float>(normal[1]);
    p.normal_z = static_cast<float>(normal[2]);
  }
}

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

core::Status StereoReconstructor::init(const StereoCalibration& calibration,
                                       const ReconstructionOptions& options) {
  matcher_.reset();
  if (core::Status valid = SurfaceBuilder::validate(options.surface); !valid) return valid;
  if (core::Status rectifier = rectifier_.init(calibration); !rectifier) return rectifier;
  if (options.matcher.disp_max >= rectifier_.image_size().width) {
    return core::Status::error("disp_max (" + std::to_string(options.matcher.disp_max) +
                               ") must be smaller than the image width (" +
                               std::to_string(rectifier_.image_size().width) + ")");
  }
  surface_builder_ = SurfaceBuilder(options.surface);
  camera_from_rectified_ = calibration.left.R.t();
  return make_matcher(options.matcher, &matcher_);
}

core::Status StereoReconstructor::reconstruct(const cv::Mat& left_raw, const cv::Mat& right_raw,
                                              bool with_cloud, Reconstruction* out) {
  if (!ready()) return core::Status::error("stereo reconstructor used before init()");
  auto start = std::chrono::steady_clock::now();
  if (core::Status s = rectifier_.rectify(left_raw, right_raw, &out->left_rect, &out->right_rect); !s) return s;
  out->rectify_ms = ms_since(start);
  start = std::chrono::steady_clock::now();
  if (core::Status s = matcher_->compute(out->left_rect, out->right_rect, out->disparity_px); !s) return s;
  out->match_ms = ms_since(start);
  out->cloud.points.clear();
  out->surface_ms = 0.0;
  if (!with_cloud) return core::Status::ok();
  start = std::chrono::steady_clock::now();
  core::Status surface = surface_builder_.build(out->disparity_px, out->left_rect, rectifier_.Q(), &out->cloud);
  rotate_cloud(camera_from_rectified_, &out->cloud);
  out->surface_ms = ms_since(start);
  return surface;
}

}  // namespace endoscan::stereo
