#include "endoscan/scan/checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace endoscan::scan::detail {

core::Status check_range(const char* owner, const char* field, double value, double lo, double hi,
                         const char* unit) {
  if (std::isfinite(value) && value >= lo && value <= hi) return core::Status::ok();
  return core::Status::error(std::string(owner) + ": " + field + " = " + fixed(value, 3) +
                             " is outside " + fixed(lo, 3) + "-" + fixed(hi, 3) + " " + unit);
}

std::string rigid_pose_problem(const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite()) return "is not finite (NaN or infinity)";
  const Eigen::Matrix3d R = pose.linear();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
    return "has a rotation that is not orthonormal";
  }
  if (R.determinant() < 0.0) return "has a reflection (determinant -1), not a rotation";
  return {};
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

std::string ms(std::int64_t duration_ns) {
  return fixed(static_cast<double>(duration_ns) / kMsToNs, 1) + " ms";
}

}  // namespace endoscan::scan::detail
