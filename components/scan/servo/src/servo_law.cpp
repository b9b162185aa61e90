#include "endoscan/scan/servo_law.hpp"

#include "endoscan/scan/pose_interpolation.hpp"
#include "endoscan/scan/servo_transforms.hpp"
#include "servo_checks.hpp"

namespace endoscan::scan {
namespace {

using core::Status;
constexpr const char* kOwner = "servo";

Status check_input(const ServoInput& input) {
  using servo_detail::check_rigid;
  if (Status s = check_rigid(kOwner, "T_base_effector (measured_cp)", input.T_base_effector); !s) {
    return s;
  }
  if (Status s = check_rigid(kOwner, "T_camera_tip (probe pose)", input.T_camera_tip); !s) {
    return s;
  }
  return check_rigid(kOwner, "T_camera_tip_desired (waypoint)", input.T_camera_tip_desired);
}

}  // namespace

const char* to_string(ServoMode mode) {
  switch (mode) {
    case ServoMode::kVisual:
      return "vs";
    case ServoMode::kKinematic:
      return "km";
  }
  return "unknown";
}

std::optional<ServoMode> parse_servo_mode(const std::string& name) {
  if (name == "vs") return ServoMode::kVisual;
  if (name == "km") return ServoMode::kKinematic;
  return std::nullopt;
}

Status validate(const ServoCalibration& calibration) {
  using servo_detail::check_rigid;
  if (Status s = check_rigid(kOwner, "T_effector_marker (T_E^M)", calibration.T_effector_marker);
      !s) {
    return s;
  }
  if (Status s = check_rigid(kOwner, "T_marker_tip (T_M^D)", calibration.T_marker_tip); !s) {
    return s;
  }
  return check_rigid(kOwner, "T_base_camera (T_B^C)", calibration.T_base_camera);
}

Status validate(const ServoLawOptions& options) {
  if (options.mode != ServoMode::kVisual && options.mode != ServoMode::kKinematic) {
    return Status::error("servo: mode is neither vs nor km");
  }
  return servo_detail::check_range(kOwner, "gain", options.gain, 0.01, 1.0, "(fraction)");
}

Status ServoLaw::configure(const ServoLawOptions& options, const ServoCalibration& calibration) {
  if (Status s = validate(options); !s) return s;
  if (Status s = validate(calibration); !s) return s;
  options_ = options;
  calibration_ = calibration;
  T_effector_tip_ = effector_tip(calibration.T_effector_marker, calibration.T_marker_tip);
  configured_ = true;
  return Status::ok();
}

Status ServoLaw::command(const ServoInput& input,
                         Eigen::Isometry3d* T_base_effector_command) const {
  if (options_.mode == ServoMode::kKinematic) {
    return kinematic_command(input.T_camera_tip_desired, T_base_effector_command);
  }
  return visual_command(input, T_base_effector_command);
}

Status ServoLaw::visual_command(const ServoInput& input,
                                Eigen::Isometry3d* T_base_effector_command) const {
  if (Status s = check_ready(T_base_effector_command); !s) return s;
  if (Status s = check_input(input); !s) return s;
  const Eigen::Isometry3d correction =
      scale_pose(tip_correction(input.T_camera_tip, input.T_camera_tip_desired), options_.gain);
  // The rigid tool: the starred calibrations equal the current ones (T_M*^D* = T_M^D,
  // T_E*^M* = T_E^M).
  Eigen::Isometry3d command = paper_servo_command(
      input.T_base_effector, calibration_.T_effector_marker, calibration_.T_marker_tip, correction,
      calibration_.T_marker_tip, calibration_.T_effector_marker);
  // Re-orthonormalised because the command comes back as the next measured_cp: in a loop the
  // product's rounding would otherwise grow (it doubles per step through the inverse).
  command.linear() = Eigen::Quaterniond(command.linear()).normalized().toRotationMatrix();
  *T_base_effector_command = command;
  return Status::ok();
}

Status ServoLaw::kinematic_command(const Eigen::Isometry3d& T_camera_tip_desired,
                                   Eigen::Isometry3d* T_base_effector_command) const {
  if (Status s = check_ready(T_base_effector_command); !s) return s;
  if (Status s = servo_detail::check_rigid(kOwner, "T_camera_tip_desired (waypoint)",
                                           T_camera_tip_desired);
      !s) {
    return s;
  }
  *T_base_effector_command =
      kinematic_servo_command(calibration_.T_base_camera, T_camera_tip_desired, T_effector_tip_);
  return Status::ok();
}

Status ServoLaw::check_ready(const Eigen::Isometry3d* out) const {
  if (!configured_) return Status::error("servo: not configured (call configure() first)");
  if (out == nullptr) return Status::error("servo: no output given (command is null)");
  return Status::ok();
}

}  // namespace endoscan::scan
