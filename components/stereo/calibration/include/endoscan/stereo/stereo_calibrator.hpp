#pragma once
/// @file stereo_calibrator.hpp
/// Zhang's chessboard calibration of a stereo camera, with per-view diagnostics.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace endoscan::stereo {

/// What to calibrate from. Defaults: OpenCV's 9x6 sample board; square_mm must be given.
/// A view is an outlier when its RMS (the worse camera's) exceeds outlier_factor x the median
/// view RMS and also outlier_floor_px (so that on near-perfect data, where every view is a
/// few hundredths of a pixel, noise alone flags nothing: no view under a tenth of a pixel is
/// worth dropping). Outliers are left out and the calibration is run again without them.
struct StereoCalibrationOptions {
  std::vector<std::string> left_files;
  std::vector<std::string> right_files;
  cv::Size board_inner_corners{9, 6};  ///< inner corners per row (width) and per column
  double square_mm = 0.0;
  double outlier_factor = 2.0;
  double outlier_floor_px = 0.1;
  /// false (default): stereoCalibrate with CALIB_FIX_INTRINSIC, each camera's intrinsics
  /// from its own calibrateCamera (robust with few views); true: a joint refinement of all
  /// intrinsics and the extrinsics (CALIB_USE_INTRINSIC_GUESS).
  bool refine_intrinsics_jointly = false;
  int min_views = 3;  ///< usable pairs needed
  /// Radial terms estimated: 2 (default, as ROS camera_calibration's --k-coefficients) fixes
  /// k3 at 0, which a 9x6 board seldom constrains and which otherwise trades off against k1,
  /// k2 and the focal length; 3 estimates k3 too (wide-angle lenses).
  int radial_coefficients = 2;
};

/// One image pair's outcome. RMS values are 0 when the corners were not found.
struct ViewReport {
  std::string left_file;
  std::string right_file;
  bool corners_found = false;
  double rms_left_px = 0.0;
  double rms_right_px = 0.0;
  bool outlier = false;
};

/// Totals of the final calibration (outliers left out).
struct StereoCalibrationReport {
  std::vector<ViewReport> views;
  double rms_left_px = 0.0;
  double rms_right_px = 0.0;
  double rms_stereo_px = 0.0;
  int views_used = 0;
};

/// Chessboard corners detected in one image pair (empty when not found in both).
struct ViewCorners {
  std::string left_file;
  std::string right_file;
  std::vector<cv::Point2f> left;
  std::vector<cv::Point2f> right;
  bool found() const { return !left.empty() && !right.empty(); }
};

/// The chessboard's inner corners in one grey image, refined to subpixel accuracy
/// (findChessboardCorners + cornerSubPix, the window sized to the corner spacing); empty when
/// the whole board is not found.
std::vector<cv::Point2f> find_chessboard_corners(const cv::Mat& gray, const cv::Size& board);

/// Reads every pair and finds the corners (findChessboardCorners + cornerSubPix). Fails
/// naming the file on an unreadable image or a size that differs from the first image's.
core::Status detect_corners(const StereoCalibrationOptions& options, cv::Size* image_size,
                            std::vector<ViewCorners>* views);

/// The calibration proper from detected corners (lets callers supply their own detections).
core::Status calibrate_from_corners(const StereoCalibrationOptions& options,
                                    const cv::Size& image_size,
                                    const std::vector<ViewCorners>& views,
                                    StereoCalibration* result, StereoCalibrationReport* report);

/// detect_corners() then calibrate_from_corners(). On success `result` holds K, D of both
/// cameras, R and P from cv::stereoRectify (ROS convention: P_right(0, 3) = -fx' * baseline,
/// zero disparity at infinity, no scaling: alpha 0), the extrinsics in metres and rms_px.
core::Status calibrate_stereo(const StereoCalibrationOptions& options, StereoCalibration* result,
                              StereoCalibrationReport* report);

}  // namespace endoscan::stereo
