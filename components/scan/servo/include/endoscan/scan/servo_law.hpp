#pragma once
/// @file servo_law.hpp
/// The servo command for one control step: visual servoing (VS) on the filtered probe pose,
/// or kinematics only (KM) for comparison. servo_transforms.hpp has the formulas.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <optional>
#include <string>

namespace endoscan::scan {

/// Which command the law computes.
enum class ServoMode {
  kVisual,     ///< VS: the paper's formula, closed on the camera's probe pose (default)
  kKinematic,  ///< KM: T_B^C · T_C^D* · (T_E^D)^-1, no camera feedback
};

const char* to_string(ServoMode mode);
/// "vs" or "km"; nullopt otherwise.
std::optional<ServoMode> parse_servo_mode(const std::string& name);

/// The fixed transforms of the rigid tool and the set-up (metres).
struct ServoCalibration {
  /// T_E^M: the marker on the end effector (hand-eye calibration, Tsai-Lenz).
  Eigen::Isometry3d T_effector_marker = Eigen::Isometry3d::Identity();
  /// T_M^D: the probe tip in the marker frame (tip calibration).
  Eigen::Isometry3d T_marker_tip = Eigen::Isometry3d::Identity();
  /// T_B^C: the camera in the robot's base frame (hand-eye calibration); KM only.
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
};

/// Ok, or an error naming the transform and what is wrong with it (not finite, not a
/// rotation).
core::Status validate(const ServoCalibration& calibration);

/// Parameters of the law.
struct ServoLawOptions {
  ServoMode mode = ServoMode::kVisual;
  /// VS only: the fraction of the measured tip correction T_D^D* commanded per step
  /// (translation and rotation angle scaled alike), default 1 (the paper's full step), range
  /// 0.01-1. Below 1 the loop converges over more steps and averages the camera's noise.
  double gain = 1.0;
};

/// Ok, or an error naming the field, its value and the allowed range.
core::Status validate(const ServoLawOptions& options);

/// What one control step knows (metres, all rigid).
struct ServoInput {
  Eigen::Isometry3d T_base_effector = Eigen::Isometry3d::Identity();  ///< T_B^E (measured_cp)
  Eigen::Isometry3d T_camera_tip = Eigen::Isometry3d::Identity();     ///< T_C^D (filtered; VS)
  Eigen::Isometry3d T_camera_tip_desired = Eigen::Isometry3d::Identity();  ///< T_C^D* (waypoint)
};

/// Computes the end-effector command T_B^E* that moves the probe tip onto a waypoint T_C^D*.
/// VS: T_B^E* = T_B^E · T_E^D · g(T_D^D*) · (T_E^D)^-1 with T_D^D* = (T_C^D)^-1 · T_C^D* and
/// g the gain's fraction of it; called every control step on the newest filtered pose it
/// drives the camera-measured tip onto the waypoint whatever the kinematic error. KM: the
/// open-loop command from the calibration alone. Every input is checked (finite, proper
/// rotation): a bad one gives an error and no command, never a wrong one. Unusable until
/// configure() succeeds. Stateless between calls, so const and safe to share across threads.
class ServoLaw {
 public:
  /// Validates and takes the options and calibration. On error nothing changes.
  core::Status configure(const ServoLawOptions& options, const ServoCalibration& calibration);
  bool configured() const { return configured_; }

  /// The command of the configured mode (KM ignores T_B^E and T_C^D).
  core::Status command(const ServoInput& input, Eigen::Isometry3d* T_base_effector_command) const;
  /// VS whatever the mode.
  core::Status visual_command(const ServoInput& input,
                              Eigen::Isometry3d* T_base_effector_command) const;
  /// KM whatever the mode.
  core::Status kinematic_command(const Eigen::Isometry3d& T_camera_tip_desired,
                                 Eigen::Isometry3d* T_base_effector_command) const;

  const ServoLawOptions& options() const { return options_; }
  const ServoCalibration& calibration() const { return calibration_; }
  /// T_E^D = T_E^M · T_M^D.
  const Eigen::Isometry3d& T_effector_tip() const { return T_effector_tip_; }

 private:
  core::Status check_ready(const Eigen::Isometry3d* out) const;

  ServoLawOptions options_;
  ServoCalibration calibration_;
  Eigen::Isometry3d T_effector_tip_ = Eigen::Isometry3d::Identity();
  bool configured_ = false;
};

}  // namespace endoscan::scan
