#pragma once
/// @file psm_kinematics.hpp
/// Kinematics of a da Vinci PSM-like remote-centre-of-motion arm with a large-needle-driver
/// wrist (frames PSM1_base -> PSM1, ARCHITECTURE.md §4).

#include "endoscan/sim/geometry.hpp"

#include <array>
#include <string>

namespace endoscan::sim {

/// Joint vector q = [outer_yaw (rad), outer_pitch (rad), outer_insertion (m), outer_roll (rad),
/// outer_wrist_pitch (rad), outer_wrist_yaw (rad)], in the dVRK's order and names.
using PsmJoints = Eigen::Matrix<double, 6, 1>;

/// Geometry and joint limits of the arm. The defaults are the dVRK PSM with a large needle
/// driver (LND 400006); the joint limits are the dVRK's rounded. Non-default values for
/// `rcm_position_m`, `joint_zero_offset` and `insertion_scale` describe a miscalibrated arm
/// (PsmErrorModel builds the "true" arm that way).
struct PsmKinematicsConfig {
  double insertion_offset_m = 0.0156;  ///< pitch axis depth below the RCM is q3 - this (dVRK 0.4318-0.4162)
  double wrist_offset_m = 0.0091;      ///< wrist pitch axis to wrist yaw axis (LND 9.1 mm)
  double ee_length_m = 0.0102;         ///< wrist yaw axis to the end-effector origin (LND jaw 10.2 mm)
  Vec3 rcm_position_m = Vec3::Zero();  ///< RCM in the base frame (the dVRK puts it at the origin)
  PsmJoints joint_zero_offset = PsmJoints::Zero();  ///< added to q before the geometry (rad, m)
  double insertion_scale = 1.0;        ///< effective insertion = scale * q3 (+ offset)
  /// The roll turns +-260 deg, as the dVRK PSM's outer_roll (more than a turn: IK picks the
  /// angle nearest to the current one).
  PsmJoints lower_limit = (PsmJoints() << -1.6, -0.9, 0.0, -4.54, -1.4, -1.4).finished();
  PsmJoints upper_limit = (PsmJoints() << 1.6, 0.9, 0.24, 4.54, 1.4, 1.4).finished();
};

/// Result of inverse kinematics: `ok` with the joints (limits not applied), or `error`.
struct PsmIkResult {
  bool ok = false;
  PsmJoints joints = PsmJoints::Zero();
  std::string error;
};

/// Forward and closed-form inverse kinematics of the PSM. Convention (a documented
/// simplification of the dVRK's modified-DH chain with the same structure): the base frame B
/// has its origin at the RCM; at q = 0 the shaft points along -z_B. Chain:
///   T_B_E = Tr(rcm) Ry(q1) Rx(q2) Rx(pi) Tz(q3 - d0) Rz(q4) Rx(q5) Tz(a) Ry(q6) Tz(l)
/// so yaw turns the shaft about y_B, pitch about the yawed x axis, insertion slides along the
/// shaft, roll turns about it, the wrist pitches about x and (9.1 mm further) yaws about y, and
/// z_E points out of the jaws (the direction the held probe looks). Inverse kinematics is
/// closed form: the yaw axis y_E and the wrist offset fix the pitch-axis point, which lies on
/// the shaft line through the RCM; the remaining rotation is a Z-X-Y Euler decomposition.
/// Inside the joint limits (|wrist pitch| < pi/2, |outer pitch| < pi/2) the solution is unique.
class PsmKinematics {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  explicit PsmKinematics(const PsmKinematicsConfig& config = {});

  Pose forward(const PsmJoints& q) const;
  PsmIkResult inverse(const Pose& T_base_ee) const;

  PsmJoints clip_to_limits(const PsmJoints& q) const;
  /// Per joint, how far q lies outside [lower, upper] (0 inside), in the joint's unit.
  PsmJoints limit_excess(const PsmJoints& q) const;

  static const std::array<std::string, 6>& joint_names();
  const PsmKinematicsConfig& config() const { return config_; }

 private:
  PsmJoints physical(const PsmJoints& q) const;
  PsmJoints from_physical(const PsmJoints& q_physical) const;
  PsmJoints wrap_into_limits(const PsmJoints& q) const;

  PsmKinematicsConfig config_;
};

/// Shaft direction (unit, base frame) for physical outer yaw and pitch; used by the error
/// model to express a sag of the shaft as yaw/pitch deflections.
Vec3 psm_shaft_direction(double yaw_rad, double pitch_rad);

}  // namespace endoscan::sim
