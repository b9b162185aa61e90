#include "endoscan/sim/psm_kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// A candidate IK solution is accepted when its FK lands within this of the goal; the closed
// form is exact to ~1e-15 m, so anything larger means the wrist-direction guess was wrong.
constexpr double kIkResidualM = 1e-9;

Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

// The shaft frame: yaw about y_B, pitch about the yawed x, flipped so z points down the shaft.
Eigen::Matrix3d shaft_rotation(double yaw, double pitch) {
  return rot_y(yaw) * rot_x(pitch) * rot_x(kPi);
}

void require(bool ok, const char* field, const char* why) {
  if (!ok) throw std::invalid_argument(std::string("PsmKinematicsConfig.") + field + ": " + why);
}

void validate(const PsmKinematicsConfig& c) {
  require(std::isfinite(c.insertion_offset_m), "insertion_offset_m", "must be finite");
  require(c.wrist_offset_m > 0.0 && c.wrist_offset_m < 0.1, "wrist_offset_m", "must be in (0, 0.1) m");
  require(c.ee_length_m >= 0.0 && c.ee_length_m < 0.2, "ee_length_m", "must be in [0, 0.2) m");
  require(c.rcm_position_m.allFinite(), "rcm_position_m", "must be finite");
  require(c.joint_zero_offset.allFinite(), "joint_zero_offset", "must be finite");
  require(c.insertion_scale > 0.5 && c.insertion_scale < 2.0, "insertion_scale", "must be in (0.5, 2)");
  require(c.lower_limit.allFinite() && c.upper_limit.allFinite(), "lower_limit/upper_limit",
          "must be finite");
  require((c.lower_limit.array() < c.upper_limit.array()).all(), "lower_limit",
          "must be below upper_limit for every joint");
}

}  // namespace

Vec3 psm_shaft_direction(double yaw_rad, double pitch_rad) {
  return shaft_rotation(yaw_rad, pitch_rad).col(2);
}

PsmKinematics::PsmKinematics(const PsmKinematicsConfig& config) : config_(config) {
  validate(config_);
}

const std::array<std::string, 6>& PsmKinematics::joint_names() {
  static const std::array<std::string, 6> names = {"outer_yaw",  "outer_pitch",       "outer_insertion",
                                                   "outer_roll", "outer_wrist_pitch", "outer_wrist_yaw"};
  return names;
}

PsmJoints PsmKinematics::physical(const PsmJoints& q) const {
  PsmJoints p = q + config_.joint_zero_offset;
  p[2] = config_.insertion_scale * q[2] + config_.joint_zero_offset[2];
  return p;
}

PsmJoints PsmKinematics::from_physical(const PsmJoints& p) const {
  PsmJoints q = p - config_.joint_zero_offset;
  q[2] = (p[2] - config_.joint_zero_offset[2]) / config_.insertion_scale;
  return q;
}

Pose PsmKinematics::forward(const PsmJoints& q) const {
  const PsmJoints p = physical(q);
  const Eigen::Matrix3d r_shaft = shaft_rotation(p[0], p[1]);
  const Eigen::Matrix3d r_wrist = r_shaft * rot_z(p[3]) * rot_x(p[4]);
  const Eigen::Matrix3d r_ee = r_wrist * rot_y(p[5]);
  Pose T = Pose::Identity();
  T.linear() = r_ee;
  T.translation() = config_.rcm_position_m + (p[2] - config_.insertion_offset_m) * r_shaft.col(2) +
                    config_.wrist_offset_m * r_wrist.col(2) + config_.ee_length_m * r_ee.col(2);
  return T;
}

namespace {

// One closed-form branch. `wrist_sign` picks which way the pitch-to-yaw link points within the
// plane normal to the yaw axis (+1: away from the RCM, the usual case); `shaft_sign` picks the
// shaft direction along the line RCM -> pitch axis (-1 would mean a negative depth, the pitch
// axis still inside the cannula). Returns physical joints.
bool solve_branch(const PsmKinematicsConfig& c, const Pose& T, double wrist_sign, double shaft_sign,
                  PsmJoints& p) {
  const Eigen::Matrix3d& R = T.linear();
  const Vec3 p_yaw = T.translation() - c.rcm_position_m - c.ee_length_m * R.col(2);
  const Vec3 y_axis = R.col(1);
  const Vec3 in_plane = p_yaw - p_yaw.dot(y_axis) * y_axis;
  if (in_plane.norm() < 1e-12) return false;
  const Vec3 p_pitch = p_yaw - c.wrist_offset_m * wrist_sign * in_plane.normalized();
  const double distance = p_pitch.norm();
  if (distance < 1e-12) return false;
  const Vec3 shaft = shaft_sign * p_pitch / distance;
  p[1] = std::asin(std::clamp(shaft.y(), -1.0, 1.0));
  p[0] = std::atan2(-shaft.x(), -shaft.z());
  p[2] = shaft_sign * distance + c.insertion_offset_m;
  const Eigen::Matrix3d M = shaft_rotation(p[0], p[1]).transpose() * R;
  p[4] = std::asin(std::clamp(M(2, 1), -1.0, 1.0));
  p[5] = std::atan2(-M(2, 0), M(2, 2));
  p[3] = std::atan2(-M(0, 1), M(1, 1));
  return true;
}

}  // namespace

PsmIkResult PsmKinematics::inverse(const Pose& T_base_ee) const {
  PsmIkResult result;
  if (!T_base_ee.matrix().allFinite()) {
    result.error = "inverse kinematics: pose is not finite";
    return result;
  }
  // Up to four geometric solutions; the first inside the joint limits wins, else the first one
  // that reproduces the pose (the caller clips or faults on its limits).
  bool found = false;
  for (const double wrist_sign : {1.0, -1.0}) {
    for (const double shaft_sign : {1.0, -1.0}) {
      PsmJoints p;
      if (!solve_branch(config_, T_base_ee, wrist_sign, shaft_sign, p)) continue;
      const PsmJoints q = wrap_into_limits(from_physical(p));
      if ((forward(q).translation() - T_base_ee.translation()).norm() > kIkResidualM) continue;
      if (limit_excess(q).maxCoeff() == 0.0) {
        result.ok = true;
        result.joints = q;
        return result;
      }
      if (!found) result.joints = q;
      found = true;
    }
  }
  result.ok = found;
  if (!found) result.error = "inverse kinematics: pose is not reachable (wrist at the RCM)";
  return result;
}

PsmJoints PsmKinematics::wrap_into_limits(const PsmJoints& q) const {
  // atan2 answers in (-pi, pi]; a zero offset can put the same angle one turn outside that.
  PsmJoints wrapped = q;
  for (const int i : {0, 1, 3, 4, 5}) {
    if (wrapped[i] > config_.upper_limit[i] && wrapped[i] - 2.0 * kPi >= config_.lower_limit[i]) {
      wrapped[i] -= 2.0 * kPi;
    } else if (wrapped[i] < config_.lower_limit[i] && wrapped[i] + 2.0 * kPi <= config_.upper_limit[i]) {
      wrapped[i] += 2.0 * kPi;
    }
  }
  return wrapped;
}

PsmJoints PsmKinematics::clip_to_limits(const PsmJoints& q) const {
  return q.cwiseMax(config_.lower_limit).cwiseMin(config_.upper_limit);
}

PsmJoints PsmKinematics::limit_excess(const PsmJoints& q) const {
  return (config_.lower_limit - q).cwiseMax(q - config_.upper_limit).cwiseMax(0.0);
}

}  // namespace endoscan::sim
