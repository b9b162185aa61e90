#include "endoscan/marker/pose_set.hpp"

#include <cmath>
#include <cstddef>
#include <random>
#include <string>

namespace endoscan::marker {
namespace {

using core::Status;

constexpr double kDegToRad = EIGEN_PI / 180.0;
constexpr double kTwoPi = 2.0 * EIGEN_PI;
/// Steps the tilt axis by the golden angle so successive axes never line up.
constexpr double kGoldenAngleRad = EIGEN_PI * 0.76393202250021030;  // pi * (3 - sqrt(5))
constexpr double kAxisJitterRad = 10.0 * kDegToRad;
constexpr int kMinCount = 4;
constexpr int kMaxCount = 200;

/// In [0, 1), from the raw 32-bit output: std::mt19937's sequence is fixed by the standard
/// while the standard distributions are not, so this keeps a seed's poses portable.
double unit(std::mt19937& rng) { return static_cast<double>(rng()) / 4294967296.0; }

double symmetric(std::mt19937& rng) { return 2.0 * unit(rng) - 1.0; }

Status check_range(const char* field, double value, double low, double high,
                   const char* unit_name) {
  if (value >= low && value <= high) return Status::ok();
  return Status::error(std::string("pose set: ") + field + " must be in [" + std::to_string(low) +
                       ", " + std::to_string(high) + "] " + unit_name + ", got " +
                       std::to_string(value));
}

/// A uniformly distributed point in the unit ball (rejection sampling).
Eigen::Vector3d unit_ball_point(std::mt19937& rng) {
  for (;;) {
    Eigen::Vector3d v(symmetric(rng), symmetric(rng), symmetric(rng));
    if (v.squaredNorm() <= 1.0) return v;
  }
}

/// The k-th rotation in E: tilt of z_E about an axis in the x_E-y_E plane, then a roll about
/// the tilted z axis (so the tilt of z is exactly the tilt angle).
Eigen::Matrix3d set_rotation(int k, double start_rad, const PoseSetOptions& options,
                             std::mt19937& rng) {
  const double axis_rad = start_rad + k * kGoldenAngleRad + kAxisJitterRad * symmetric(rng);
  const double tilt_rad = options.max_tilt_deg * kDegToRad * (0.5 + 0.5 * unit(rng));
  const double roll_sign = (k % 2 == 0) ? 1.0 : -1.0;
  const double roll_rad = roll_sign * options.max_roll_deg * kDegToRad * (0.3 + 0.7 * unit(rng));
  const Eigen::Vector3d tilt_axis(std::cos(axis_rad), std::sin(axis_rad), 0.0);
  return (Eigen::AngleAxisd(tilt_rad, tilt_axis) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

}  // namespace

Status validate_pose_set_options(const PoseSetOptions& options) {
  if (options.count < kMinCount || options.count > kMaxCount) {
    return Status::error("pose set: count must be in [" + std::to_string(kMinCount) + ", " +
                         std::to_string(kMaxCount) + "], got " + std::to_string(options.count));
  }
  if (Status s = check_range("max_tilt_deg", options.max_tilt_deg, 5.0, 60.0, "deg"); !s) {
    return s;
  }
  if (Status s = check_range("max_roll_deg", options.max_roll_deg, 0.0, 90.0, "deg"); !s) {
    return s;
  }
  return check_range("max_offset_mm", options.max_offset_mm, 0.0, 50.0, "mm");
}

std::vector<Eigen::Isometry3d> hand_eye_pose_set(const Eigen::Isometry3d& T_base_ee_centre,
                                                 const PoseSetOptions& options) {
  std::vector<Eigen::Isometry3d> poses;
  if (!validate_pose_set_options(options)) return poses;
  poses.reserve(static_cast<std::size_t>(options.count));
  std::mt19937 rng(options.seed);
  const double start_rad = kTwoPi * unit(rng);
  for (int k = 0; k < options.count; ++k) {
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    delta.linear() = set_rotation(k, start_rad, options, rng);
    delta.translation() = 1e-3 * options.max_offset_mm * unit_ball_point(rng);
    poses.push_back(T_base_ee_centre * delta);
  }
  return poses;
}

std::vector<Eigen::Isometry3d> pivot_pose_set(const Eigen::Isometry3d& T_base_ee_centre,
                                              const Eigen::Vector3d& p_tip_ee_m,
                                              const PoseSetOptions& options) {
  std::vector<Eigen::Isometry3d> poses;
  if (!validate_pose_set_options(options) || !p_tip_ee_m.allFinite()) return poses;
  poses.reserve(static_cast<std::size_t>(options.count));
  std::mt19937 rng(options.seed);
  const double start_rad = kTwoPi * unit(rng);
  for (int k = 0; k < options.count; ++k) {
    Eigen::Isometry3d rotation = Eigen::Isometry3d::Identity();
    rotation.linear() = set_rotation(k, start_rad, options, rng);
    poses.push_back(T_base_ee_centre * Eigen::Translation3d(p_tip_ee_m) * rotation *
                    Eigen::Translation3d(-p_tip_ee_m));
  }
  return poses;
}

}  // namespace endoscan::marker
