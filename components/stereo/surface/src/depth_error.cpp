#include "endoscan/stereo/depth_error.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace endoscan::stereo {

DepthErrorStats depth_error(const cv::Mat& z_estimated_m, const cv::Mat& z_true_m,
                            const cv::Mat& mask) {
  CV_Assert(z_estimated_m.type() == CV_32F && z_true_m.type() == CV_32F &&
            z_estimated_m.size() == z_true_m.size());
  std::vector<double> errors_mm;
  int with_truth = 0;
  for (int row = 0; row < z_true_m.rows; ++row) {
    for (int col = 0; col < z_true_m.cols; ++col) {
      if (!mask.empty() && mask.at<std::uint8_t>(row, col) == 0) continue;
      const float truth = z_true_m.at<float>(row, col);
      if (!(truth > 0.0F)) continue;
      ++with_truth;
      const float estimate = z_estimated_m.at<float>(row, col);
      if (estimate > 0.0F) errors_mm.push_back((estimate - truth) * 1e3);
    }
  }
  return depth_error_stats(std::move(errors_mm), with_truth);
}

DepthErrorStats depth_error_stats(std::vector<double> errors_mm, int pixels_with_truth) {
  DepthErrorStats stats;
  stats.pixels_compared = static_cast<int>(errors_mm.size());
  if (errors_mm.empty()) return stats;
  stats.density = pixels_with_truth > 0 ? static_cast<double>(errors_mm.size()) / pixels_with_truth : 0.0;
  double sum_abs = 0.0, sum_sq = 0.0, sum = 0.0;
  for (const double e : errors_mm) {
    sum_abs += std::abs(e);
    sum_sq += e * e;
    sum += e;
  }
  const auto n = static_cast<double>(errors_mm.size());
  stats.mae_mm = sum_abs / n;
  stats.rms_mm = std::sqrt(sum_sq / n);
  stats.bias_mm = sum / n;
  stats.mae_std_mm = std::sqrt(std::max(0.0, sum_sq / n - stats.mae_mm * stats.mae_mm));
  std::vector<double> absolute(errors_mm.size());
  std::transform(errors_mm.begin(), errors_mm.end(), absolute.begin(), [](double e) { return std::abs(e); });
  auto middle = absolute.begin() + static_cast<std::ptrdiff_t>(absolute.size() / 2);
  std::nth_element(absolute.begin(), middle, absolute.end());
  stats.median_abs_mm = *middle;
  return stats;
}

cv::Mat depth_from_disparity(const cv::Mat& disparity_px, const cv::Matx44d& Q) {
  CV_Assert(disparity_px.type() == CV_32F);
  cv::Mat depth(disparity_px.size(), CV_32F, cv::Scalar(0));
  for (int row = 0; row < disparity_px.rows; ++row) {
    for (int col = 0; col < disparity_px.cols; ++col) {
      const double d = disparity_px.at<float>(row, col);
      if (!(d > 0.0)) continue;
      const double w = Q(3, 2) * d + Q(3, 3);
      const double z = w != 0.0 ? Q(2, 3) / w : 0.0;
      if (z > 0.0 && std::isfinite(z)) depth.at<float>(row, col) = static_cast<float>(z);
    }
  }
  return depth;
}

}  // namespace endoscan::stereo
