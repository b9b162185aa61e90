#pragma once
/// @file camera_correction.hpp
/// The camera's correction of the arm's kinematics, estimated continuously: what makes
/// visual servoing stable on a camera that sees the tip ~60 ms late.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

namespace endoscan::scan {

/// Parameters of CameraCorrection.
struct CameraCorrectionOptions {
  /// Time constant of the low-pass on the correction, s (default 0.2, range 0.01-10). Well
  /// above the camera's latency (~40-80 ms), so the loop through the camera cannot ring.
  double time_constant_s = 0.2;
};

core::Status validate(const CameraCorrectionOptions& options);

/// F = T_C^D(camera) · T_C^D(kinematics)^-1: how far the camera sees the tip from where the
/// calibration and measured_cp put it (T_C^D(kinematics) = T_C^B · T_B^E · T_E^D), low-passed
/// (translation exponentially, rotation by slerp) with the time constant. The servo then
/// commands T_B^E* = T_B^C · F^-1 · T_C^D* · (T_E^D)^-1, so the camera-seen tip lands on
/// T_C^D*. At a standstill this is the paper's VS command (T_D^D* taken from the camera),
/// but the desired path feeds forward through the kinematics at once and only the slowly
/// varying kinematic error goes round the delayed camera loop: the paper's form, applied at
/// full gain every 10 ms on a pose 60 ms old, corrects the same error six times and
/// diverges (measured on the simulator). Not thread-safe; no exceptions.
class CameraCorrection {
 public:
  core::Status configure(const CameraCorrectionOptions& options);
  void reset() { initialised_ = false; }
  /// One step dt_s (> 0) later: blends in the newest discrepancy. The first call takes it whole.
  void update(const Eigen::Isometry3d& T_camera_tip_seen, const Eigen::Isometry3d& T_camera_tip_kinematic,
              double dt_s);
  /// Like update(), with a longer time constant for this step (e.g. in contact).
  void update(const Eigen::Isometry3d& T_camera_tip_seen, const Eigen::Isometry3d& T_camera_tip_kinematic,
              double dt_s, double time_constant_s);
  bool initialised() const { return initialised_; }
  /// F (identity before the first update).
  const Eigen::Isometry3d& correction() const { return F_; }
  /// The tip pose the kinematics must be given so that the camera sees T_C^D*: F^-1 · T_C^D*.
  Eigen::Isometry3d kinematic_target(const Eigen::Isometry3d& T_camera_tip_desired) const;

 private:
  CameraCorrectionOptions options_;
  Eigen::Isometry3d F_ = Eigen::Isometry3d::Identity();
  bool initialised_ = false;
};

}  // namespace endoscan::scan
