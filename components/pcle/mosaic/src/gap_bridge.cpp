#include "endoscan/pcle/gap_bridge.hpp"

#include <algorithm>
#include <cstdlib>

namespace endoscan::pcle {
namespace {

constexpr double kNsPerS = 1e9;
constexpr double kUmPerM = 1e6;

}  // namespace

GapBridge::GapBridge(const GapBridgeOptions& options) : options_(options) {}

void GapBridge::add_pose(std::int64_t stamp_ns, const Eigen::Isometry3d& T_camera_tip) {
  poses_.push_back({stamp_ns, T_camera_tip});
  while (poses_.size() > options_.max_poses) poses_.pop_front();
}

std::optional<Eigen::Isometry3d> GapBridge::pose_near(std::int64_t stamp_ns, std::int64_t max_age_ns) const {
  for (auto it = poses_.rbegin(); it != poses_.rend(); ++it) {
    if (std::llabs(it->stamp_ns - stamp_ns) <= max_age_ns) return it->T_camera_tip;
  }
  return std::nullopt;
}

void GapBridge::start_region(const Eigen::Isometry3d& T_camera_image, double um_per_px) {
  origin_ = T_camera_image;
  um_per_px_ = um_per_px;
  offset_px_ = cv::Point2d();
  offset_samples_ = 0;
}

void GapBridge::clear_region() {
  origin_.reset();
  offset_px_ = cv::Point2d();
  offset_samples_ = 0;
}

// Least squares p(t) = a + b (t - stamp) over the window: a is the tip at the stamp, also
// when every pose is older (constant velocity over a fifth of a second).
std::optional<std::int64_t> GapBridge::newest_fit_pose_ns(std::int64_t stamp_ns) const {
  const std::int64_t last_ns = stamp_ns + options_.fit_after_ns;
  std::optional<std::int64_t> newest_ns;
  for (const StampedPose& pose : poses_) {
    if (pose.stamp_ns <= last_ns && (!newest_ns || pose.stamp_ns > *newest_ns)) newest_ns = pose.stamp_ns;
  }
  return newest_ns;
}

std::optional<std::int64_t> GapBridge::pose_lag_ns(std::int64_t stamp_ns) const {
  const std::optional<std::int64_t> newest_ns = newest_fit_pose_ns(stamp_ns);
  if (!newest_ns) return std::nullopt;
  return stamp_ns - *newest_ns;
}

std::optional<Eigen::Vector3d> GapBridge::tip_at(std::int64_t stamp_ns) const {
  const std::int64_t last_ns = stamp_ns + options_.fit_after_ns;
  const std::optional<std::int64_t> newest_ns = newest_fit_pose_ns(stamp_ns);
  if (!newest_ns || stamp_ns - *newest_ns > options_.max_extrapolation_ns) return std::nullopt;
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_tp = Eigen::Vector3d::Zero();
  double sum_t = 0.0;
  double sum_tt = 0.0;
  int n = 0;
  for (const StampedPose& pose : poses_) {
    if (pose.stamp_ns > last_ns || pose.stamp_ns < *newest_ns - options_.fit_span_ns) continue;
    const double t_s = static_cast<double>(pose.stamp_ns - stamp_ns) / kNsPerS;
    const Eigen::Vector3d& p = pose.T_camera_tip.translation();
    sum_p += p;
    sum_tp += t_s * p;
    sum_t += t_s;
    sum_tt += t_s * t_s;
    ++n;
  }
  const Eigen::Vector3d mean_p = sum_p / n;
  const double mean_t = sum_t / n;
  const double var_t = sum_tt / n - mean_t * mean_t;
  constexpr double kMinSpreadS2 = 1e-4;  // poses within ~10 ms of each other: no slope
  if (n < 2 || var_t < kMinSpreadS2) return mean_p;
  const Eigen::Vector3d slope = (sum_tp / n - mean_t * mean_p) / var_t;
  return Eigen::Vector3d(mean_p - slope * mean_t);
}

std::optional<cv::Point2d> GapBridge::camera_px(std::int64_t stamp_ns) const {
  if (!origin_) return std::nullopt;
  const std::optional<Eigen::Vector3d> tip_m = tip_at(stamp_ns);
  if (!tip_m) return std::nullopt;
  const Eigen::Vector3d in_image_m = origin_->linear().transpose() * (*tip_m - origin_->translation());
  return cv::Point2d(in_image_m.x(), in_image_m.y()) * (kUmPerM / um_per_px_);
}

void GapBridge::observe(std::int64_t stamp_ns, cv::Point2d mosaic_px) {
  const std::optional<cv::Point2d> camera = camera_px(stamp_ns);
  if (!camera) return;
  offset_samples_ = std::min(offset_samples_ + 1, std::max(1, options_.offset_frames));
  offset_px_ += (mosaic_px - *camera - offset_px_) * (1.0 / offset_samples_);
}

std::optional<cv::Point2d> GapBridge::predict(std::int64_t stamp_ns) const {
  const std::optional<cv::Point2d> camera = camera_px(stamp_ns);
  if (!camera) return std::nullopt;
  return *camera + offset_px_;
}

}  // namespace endoscan::pcle
