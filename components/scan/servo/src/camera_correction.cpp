#include "endoscan/scan/camera_correction.hpp"

#include "endoscan/scan/checks.hpp"
#include "endoscan/scan/pose_interpolation.hpp"

#include <cmath>

namespace endoscan::scan {

core::Status validate(const CameraCorrectionOptions& options) {
  return detail::check_range("CameraCorrectionOptions", "time_constant_s", options.time_constant_s, 0.01, 10.0, "s");
}

core::Status CameraCorrection::configure(const CameraCorrectionOptions& options) {
  if (core::Status s = validate(options); !s) return s;
  options_ = options;
  return core::Status::ok();
}

void CameraCorrection::update(const Eigen::Isometry3d& T_camera_tip_seen, const Eigen::Isometry3d& T_camera_tip_kinematic,
                              double dt_s) {
  update(T_camera_tip_seen, T_camera_tip_kinematic, dt_s, options_.time_constant_s);
}

void CameraCorrection::update(const Eigen::Isometry3d& T_camera_tip_seen, const Eigen::Isometry3d& T_camera_tip_kinematic,
                              double dt_s, double time_constant_s) {
  const Eigen::Isometry3d discrepancy = T_camera_tip_seen * T_camera_tip_kinematic.inverse();
  if (!initialised_) {
    F_ = discrepancy;
    initialised_ = true;
    return;
  }
  const double alpha = 1.0 - std::exp(-std::max(dt_s, 0.0) / time_constant_s);
  F_ = interpolate_pose(F_, discrepancy, alpha);
}

Eigen::Isometry3d CameraCorrection::kinematic_target(const Eigen::Isometry3d& T_camera_tip_desired) const {
  return F_.inverse() * T_camera_tip_desired;
}

}  // namespace endoscan::scan
