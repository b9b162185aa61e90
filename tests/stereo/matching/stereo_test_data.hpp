#pragma once
// Test pairs with known disparity: synthetic random texture, Middlebury Aloe, the simulator.
#include <opencv2/core.hpp>

#include <string>

namespace endoscan::stereo::test {

/// Band-limited random texture (noise upsampled by `scale` with cubic interpolation), CV_8UC1.
cv::Mat random_texture(cv::Size size, unsigned seed, int scale = 2);

/// A pair of the plane d(u, v) = d0 + a u + b v (left disparity), right image warped from the
/// left texture; `truth` receives d(u, v) per left pixel (CV_32F).
struct SyntheticPair {
  cv::Mat left, right, truth;
};
SyntheticPair plane_pair(cv::Size size, double d0, double a, double b, unsigned seed);

/// Disparity-error statistics over pixels where `mask` is set (CV_8U) and truth is known.
struct ErrorStats {
  double density = 0.0;        ///< valid (d > 0) / evaluated pixels
  double median_abs_px = 0.0;  ///< over valid pixels
  double bad_rate = 0.0;       ///< |d - truth| > threshold among valid pixels
  double bad_all_rate = 0.0;   ///< same with invalid pixels counted as bad
};
ErrorStats error_stats(const cv::Mat& disparity, const cv::Mat& truth, const cv::Mat& mask,
                       double threshold_px);

/// Middlebury Aloe from OpenCV's sample data (grey images, ground truth CV_32F px, 0 unknown).
struct AloePair {
  cv::Mat left, right, truth;
};
AloePair load_aloe();

/// The simulator's default tissue (render_tissue_only), rectified with the CameraInfo K, D, R,
/// P; `truth` is fx' * baseline / z of the left depth remapped to the rectified image (0 off
/// the tissue).
struct SimPair {
  cv::Mat left, right, truth;
};
SimPair render_sim_pair();

}  // namespace endoscan::stereo::test
