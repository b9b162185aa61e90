#include "servo_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace endoscan::scan::servo_detail {

core::Status check_range(const char* owner, const char* field, double value, double lo, double hi,
                         const char* unit) {
  if (std::isfinite(value) && value >= lo && value <= hi) return core::Status::ok();
  return core::Status::error(std::string(owner) + ": " + field + " = " + fixed(value) +
                             " is outside " + fixed(lo) + "-" + fixed(hi) + " " + unit);
}

core::Status check_rigid(const char* owner, const char* name, const Eigen::Isometry3d& pose) {
  const std::string prefix = std::string(owner) + ": " + name + " ";
  if (!pose.matrix().allFinite()) return core::Status::error(prefix + "is not finite (NaN or inf)");
  const Eigen::Matrix3d R = pose.linear();
  // 1e-6: far above the rounding of poses built from quaternions or products of them, far
  // below any scale or shear a wrong calibration file would carry.
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
    return core::Status::error(prefix + "has a rotation that is not orthonormal");
  }
  if (R.determinant() < 0.0) {
    return core::Status::error(prefix + "has a reflection (determinant -1), not a rotation");
  }
  return core::Status::ok();
}

double rotation_angle_deg(const Eigen::Matrix3d& rotation) {
  const double c = std::clamp((rotation.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) / kDegToRad;
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

}  // namespace endoscan::scan::servo_detail
