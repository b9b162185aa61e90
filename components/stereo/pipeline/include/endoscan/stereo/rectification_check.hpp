#pragma once
/// @file rectification_check.hpp
/// Is a pair that is said to be rectified really rectified? Matching an unrectified pair
/// along rows gives a plausible-looking but wrong disparity map, so ask the images.

#include "endoscan/core/status.hpp"

#include <opencv2/core.hpp>

namespace endoscan::stereo {

/// The vertical offsets of feature matches between the two images.
struct RectificationCheck {
  int matches = 0;              ///< cross-checked ORB matches used
  double median_abs_dy_px = 0;  ///< median |v_left - v_right|
};

/// ORB features in both images, brute-force Hamming matches kept only when they are each
/// other's best and clearly better than the second best; measures the rows they differ by.
RectificationCheck measure_row_alignment(const cv::Mat& left, const cv::Mat& right);

/// Ok when the pair looks rectified (median |dy| <= max_dy_px) or has too few features to
/// tell (fewer than min_matches); otherwise an error that says to pass the calibration.
core::Status check_rectified(const cv::Mat& left, const cv::Mat& right, double max_dy_px = 1.5,
                             int min_matches = 20);

}  // namespace endoscan::stereo
