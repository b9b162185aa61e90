#pragma once
/// @file psm_error_model.hpp
/// Why a tendon-driven PSM is not where its kinematics says: the joint-level plant of the
/// simulated arm (servo, cables, calibration) and its ground truth.

#include "endoscan/sim/psm_kinematics.hpp"

#include <cstdint>
#include <random>

namespace endoscan::sim {

/// Every parameter of the error model; defaults are tuned so that following a trajectory on
/// kinematics alone errs like the paper's dVRK (0.36-0.92 mm per trial, 0.63 mm and 3.6 deg on
/// average, hand-eye error included; see tests/sim/test_psm.cpp). Joint-indexed values use
/// the PsmJoints order and units (rad, rad, m, rad, rad, rad).
struct PsmErrorModelConfig {
  /// Seeds the calibration draw and the measurement noise: one seed, one physical arm.
  std::uint32_t seed = 1;

  // (a) Kinematic calibration residuals, constant per seed. The two dominant ones have a fixed
  // size and a random direction (a calibration is known to leave about this much; which way is
  // the luck of the draw); the others are drawn as sign * max * U(calibration_min_fraction, 1).
  /// True RCM vs nominal, m, random direction. It also carries the hand-eye registration
  /// residual that the paper's kinematics-only figure includes.
  double rcm_offset_m = 0.00055;
  /// Rotation of the true end-effector frame about its own origin (tool-tip offset / probe grasp
  /// calibration), rad (3.4 deg), random axis: turns the probe without moving its tip.
  double tool_rotation_error_rad = 0.06;
  /// Joint zero offsets: 0.03 deg outer yaw/pitch, 0.2 mm insertion, 1.1 deg roll, 0.46 deg wrist.
  PsmJoints joint_zero_error_max = (PsmJoints() << 0.0006, 0.0006, 0.0002, 0.02, 0.008, 0.008).finished();
  double insertion_scale_error_max = 0.0015;  ///< relative (0.15 % of insertion)
  double wrist_offset_error_max_m = 0.0001;   ///< pitch-to-yaw link length
  double ee_length_error_max_m = 0.0001;      ///< yaw axis to end effector
  double calibration_min_fraction = 0.5;

  // (b) Configuration-dependent (cable-stretch-like) deflections.
  Vec3 gravity_direction_base = Vec3(0.0, 0.0, -1.0);  ///< unit, base frame
  /// The shaft droops towards gravity by this * depth * |g x shaft| rad (tip sag ~ depth^2).
  double shaft_sag_rad_per_m = 0.06;
  /// The insertion cable stretches by this * (g . shaft) m (instrument weight along the shaft).
  double insertion_stretch_m = 0.0001;
  /// Wrist pitch and yaw fall short by this fraction of their angle (tension holds the angle).
  double wrist_stretch_fraction = 0.015;

  // (c) Backlash: full dead band per joint (the true joint lags until the band is crossed);
  // the dVRK's distal cable-driven joints (roll, wrist) have it, the outer joints not.
  // Roll 1.5 deg, wrist pitch and yaw 0.8 deg.
  PsmJoints backlash_rad = (PsmJoints() << 0.0, 0.0, 0.0, 0.026, 0.014, 0.014).finished();

  // (d) Servo: first-order tracking of the setpoint, then a per-joint rate limit.
  double servo_time_constant_s = 0.03;
  PsmJoints rate_limit = (PsmJoints() << 2.0, 2.0, 0.2, 4.0, 4.0, 4.0).finished();  ///< per s

  // (e) Gaussian noise (standard deviation) on the reported joints, redrawn every step.
  PsmJoints measurement_noise_std = (PsmJoints() << 2e-5, 2e-5, 5e-6, 1e-4, 1e-4, 1e-4).finished();

  /// A perfect arm: no calibration, deflection, backlash or noise (servo lag kept).
  static PsmErrorModelConfig ideal();
};

/// The joint-level plant of the simulated PSM. Per step, the motors track the setpoint through
/// a first-order lag and rate limits (`motor_joints`, what the dVRK's motor encoders report, so
/// `measured_joints` = motor + noise); the distal joints follow the motors through a backlash
/// dead band; gravity and cable tension deflect the joints (`actual_joints`); and the true end
/// effector is the FK of the actual joints through the miscalibrated "true" kinematics (and the
/// tool-frame rotation error). Hence measured_cp = FK_nominal(measured_joints) while the true
/// pose = FK_true(actual_joints). Seeded:
/// the same seed and command sequence give the same arm and the same noise.
class PsmErrorModel {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  PsmErrorModel(const PsmErrorModelConfig& config, const PsmKinematicsConfig& nominal);

  /// The arm at rest at `q`: motors there, backlash centred.
  void reset(const PsmJoints& q);
  /// Powered: the motors move toward `q_setpoint` for `dt_s` (> 0, at most 0.1 s; the lag is
  /// integrated exactly for a constant setpoint, rate limits per step).
  void step(const PsmJoints& q_setpoint, double dt_s);
  /// Unpowered: nothing moves; the measurement noise is redrawn.
  void hold();

  const PsmJoints& motor_joints() const { return motor_; }
  const PsmJoints& motor_velocity() const { return velocity_; }
  const PsmJoints& measured_joints() const { return measured_; }
  const PsmJoints& actual_joints() const { return actual_; }
  Pose true_pose() const;
  const PsmKinematics& true_kinematics() const { return true_kinematics_; }
  const PsmErrorModelConfig& config() const { return config_; }

  /// The configuration-dependent deflection (b) at motor joints `q` (exposed for tests).
  PsmJoints deflection(const PsmJoints& q) const;

 private:
  PsmKinematicsConfig draw_true_kinematics(const PsmKinematicsConfig& nominal);
  double draw_signed(double max);
  Vec3 draw_direction();
  void update_outputs();

  PsmErrorModelConfig config_;
  std::mt19937 rng_;
  PsmKinematics true_kinematics_;
  Eigen::Matrix3d tool_rotation_error_ = Eigen::Matrix3d::Identity();
  PsmJoints motor_ = PsmJoints::Zero();
  PsmJoints velocity_ = PsmJoints::Zero();
  PsmJoints backlash_out_ = PsmJoints::Zero();
  PsmJoints actual_ = PsmJoints::Zero();
  PsmJoints measured_ = PsmJoints::Zero();
};

}  // namespace endoscan::sim
