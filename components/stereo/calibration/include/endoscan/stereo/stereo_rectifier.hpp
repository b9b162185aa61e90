#pragma once
/// @file stereo_rectifier.hpp
/// Raw (distorted) stereo pairs -> rectified pairs whose epipolar lines are image rows.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <opencv2/core.hpp>

namespace endoscan::stereo {

/// Rectifies raw pairs of a horizontal stereo camera with the R and P of each camera's
/// calibration (the ROS convention, so a simulator's or a driver's camera_info works as well
/// as our own calibration): cv::initUndistortRectifyMap maps computed once, cv::remap per
/// pair. Also gives the rectified geometry a matcher needs: the common focal length, the
/// baseline and Q, the 4x4 disparity-to-depth matrix exactly as cv::stereoRectify builds it
/// (X, Y, Z, W) = Q (u, v, d, 1). Rectified images have the calibration's image size.
/// Immutable after init(); rectify() is const and safe to call from several threads.
class StereoRectifier {
 public:
  StereoRectifier() = default;

  /// Builds the maps. Fails (message naming the field) on an empty image size, a P that is
  /// not a rectified projection (fx' <= 0, Tx == 0, vertical stereo) or mismatched sizes.
  core::Status init(const StereoCalibration& calibration);
  bool ready() const { return !left_map_x_.empty(); }

  /// Raw pair -> rectified pair (bilinear). Fails if not ready or if an image is empty or not
  /// the calibrated size.
  core::Status rectify(const cv::Mat& left_raw, const cv::Mat& right_raw, cv::Mat* left_rect,
                       cv::Mat* right_rect) const;

  double focal_px() const { return focal_px_; }      ///< fx' of the rectified pair
  double baseline_m() const { return baseline_m_; }  ///< -Tx / fx' (positive: right at +x)
  const cv::Matx44d& Q() const { return Q_; }
  cv::Size image_size() const { return image_size_; }
  const cv::Matx34d& P_left() const { return P_left_; }
  const cv::Matx34d& P_right() const { return P_right_; }

 private:
  core::Status check_image(const cv::Mat& image, const char* which) const;

  cv::Size image_size_;
  cv::Mat left_map_x_, left_map_y_, right_map_x_, right_map_y_;
  cv::Matx34d P_left_ = cv::Matx34d::zeros();
  cv::Matx34d P_right_ = cv::Matx34d::zeros();
  cv::Matx44d Q_ = cv::Matx44d::zeros();
  double focal_px_ = 0.0;
  double baseline_m_ = 0.0;
};

}  // namespace endoscan::stereo
