#pragma once
/// @file depth_error.hpp
/// Depth error of a reconstruction against a ground-truth depth map (the simulator's).

#include <opencv2/core.hpp>

#include <vector>

namespace endoscan::stereo {

/// Statistics of z_estimated - z_true over the pixels where both exist, in millimetres.
struct DepthErrorStats {
  int pixels_compared = 0;
  double density = 0.0;       ///< compared / pixels with a true depth
  double mae_mm = 0.0;        ///< mean |error|
  double mae_std_mm = 0.0;    ///< standard deviation of |error| (the paper's "±")
  double rms_mm = 0.0;
  double bias_mm = 0.0;       ///< mean signed error: a constant depth offset shows here
  double median_abs_mm = 0.0;
};

/// z_estimated_m, z_true_m: CV_32F depth maps of the same (rectified left) image in metres,
/// 0 where unknown. mask (optional, CV_8U): only non-zero pixels are compared.
DepthErrorStats depth_error(const cv::Mat& z_estimated_m, const cv::Mat& z_true_m,
                            const cv::Mat& mask = cv::Mat());

/// The same statistics from signed errors (mm) and the number of pixels that had a truth.
DepthErrorStats depth_error_stats(std::vector<double> errors_mm, int pixels_with_truth);

/// Depth (z, metres) of each pixel of a disparity map through the pair's Q matrix
/// (z = f * baseline / (d - (cx - cx_right))), 0 where d <= 0 or the depth is not positive.
cv::Mat depth_from_disparity(const cv::Mat& disparity_px, const cv::Matx44d& Q);

}  // namespace endoscan::stereo
