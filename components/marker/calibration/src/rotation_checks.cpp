#include "rotation_checks.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>

namespace endoscan::marker::detail {
namespace {

constexpr double kRadToDeg = 180.0 / EIGEN_PI;
constexpr double kRigidTolerance = 1e-6;

/// One end of the pair of rotations furthest apart, and their angle in degrees.
std::pair<std::size_t, double> widest_reference(const std::vector<Eigen::Matrix3d>& rotations) {
  std::size_t reference = 0;
  double widest_deg = 0.0;
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    for (std::size_t j = i + 1; j < rotations.size(); ++j) {
      const double angle_deg = rotation_angle_deg(rotations[i].transpose() * rotations[j]);
      if (angle_deg > widest_deg) {
        widest_deg = angle_deg;
        reference = i;
      }
    }
  }
  return {reference, widest_deg};
}

/// Largest sign-free angle between two of the unit axes, in degrees.
double axis_spread_deg(const std::vector<Eigen::Vector3d>& axes) {
  double spread_deg = 0.0;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    for (std::size_t j = i + 1; j < axes.size(); ++j) {
      const double cosine = std::min(1.0, std::abs(axes[i].dot(axes[j])));
      spread_deg = std::max(spread_deg, std::acos(cosine) * kRadToDeg);
    }
  }
  return spread_deg;
}

}  // namespace

std::string rigid_pose_problem(const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite()) return "has non-finite values";
  const Eigen::Matrix3d rotation = pose.linear();
  const double orthonormality =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthonormality > kRigidTolerance) {
    return "rotation is not orthonormal (normalise the quaternion it came from)";
  }
  if (rotation.determinant() < 0.0) return "rotation is a reflection (determinant -1)";
  return {};
}

double rotation_angle_deg(const Eigen::Matrix3d& rotation) {
  const Eigen::Quaterniond q(rotation);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * kRadToDeg;
}

RotationSpread rotation_spread(const std::vector<Eigen::Matrix3d>& rotations,
                               double min_angle_deg) {
  RotationSpread spread;
  if (rotations.size() < 2) return spread;
  const auto [reference, widest_deg] = widest_reference(rotations);
  spread.max_angle_deg = widest_deg;
  std::vector<Eigen::Vector3d> axes;
  for (const Eigen::Matrix3d& rotation : rotations) {
    const Eigen::AngleAxisd relative(rotations[reference].transpose() * rotation);
    if (relative.angle() * kRadToDeg >= 0.5 * min_angle_deg) axes.push_back(relative.axis());
  }
  spread.axis_spread_deg = axis_spread_deg(axes);
  return spread;
}

std::string fixed(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f", value);
  return text;
}

Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& matrix) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(matrix, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  // A reflection would be the nearest orthogonal matrix for badly scattered inputs; flip the
  // weakest direction to stay a rotation.
  correction(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * correction * svd.matrixV().transpose();
}

}  // namespace endoscan::marker::detail
