#include "endoscan/stereo/rectification_check.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace endoscan::stereo {
namespace {

cv::Mat grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat out;
  cv::cvtColor(image, out, cv::COLOR_BGR2GRAY);
  return out;
}

/// Matches that are mutual best matches and pass Lowe's ratio test (0.8).
std::vector<cv::DMatch> distinct_matches(const cv::Mat& left_descriptors,
                                         const cv::Mat& right_descriptors) {
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> forward, backward;
  matcher.knnMatch(left_descriptors, right_descriptors, forward, 2);
  matcher.knnMatch(right_descriptors, left_descriptors, backward, 1);
  std::vector<cv::DMatch> kept;
  for (const auto& pair : forward) {
    if (pair.size() < 2 || pair[0].distance > 0.8F * pair[1].distance) continue;
    const auto& back = backward[static_cast<std::size_t>(pair[0].trainIdx)];
    if (!back.empty() && back[0].trainIdx == pair[0].queryIdx) kept.push_back(pair[0]);
  }
  return kept;
}

}  // namespace

RectificationCheck measure_row_alignment(const cv::Mat& left, const cv::Mat& right) {
  cv::Ptr<cv::ORB> orb = cv::ORB::create(1500);
  std::vector<cv::KeyPoint> left_points, right_points;
  cv::Mat left_descriptors, right_descriptors;
  orb->detectAndCompute(grey(left), cv::noArray(), left_points, left_descriptors);
  orb->detectAndCompute(grey(right), cv::noArray(), right_points, right_descriptors);
  RectificationCheck check;
  if (left_descriptors.empty() || right_descriptors.empty()) return check;
  std::vector<double> dy;
  for (const cv::DMatch& m : distinct_matches(left_descriptors, right_descriptors)) {
    dy.push_back(std::abs(left_points[static_cast<std::size_t>(m.queryIdx)].pt.y -
                          right_points[static_cast<std::size_t>(m.trainIdx)].pt.y));
  }
  check.matches = static_cast<int>(dy.size());
  if (dy.empty()) return check;
  auto middle = dy.begin() + static_cast<std::ptrdiff_t>(dy.size() / 2);
  std::nth_element(dy.begin(), middle, dy.end());
  check.median_abs_dy_px = *middle;
  return check;
}

core::Status check_rectified(const cv::Mat& left, const cv::Mat& right, double max_dy_px,
                             int min_matches) {
  const RectificationCheck check = measure_row_alignment(left, right);
  if (check.matches < min_matches || check.median_abs_dy_px <= max_dy_px) return core::Status::ok();
  return core::Status::error(
      "the pair does not look rectified: matching features differ by " +
      std::to_string(check.median_abs_dy_px) + " px in rows (median of " +
      std::to_string(check.matches) + " matches); pass --calib with the stereo calibration "
      "(endoscan calibrate stereo writes one)");
}

}  // namespace endoscan::stereo
