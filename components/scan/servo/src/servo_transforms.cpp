#include "endoscan/scan/servo_transforms.hpp"

namespace endoscan::scan {

Eigen::Isometry3d tip_correction(const Eigen::Isometry3d& T_camera_tip,
                                 const Eigen::Isometry3d& T_camera_tip_desired) {
  return T_camera_tip.inverse(Eigen::Isometry) * T_camera_tip_desired;
}

Eigen::Isometry3d effector_tip(const Eigen::Isometry3d& T_effector_marker,
                               const Eigen::Isometry3d& T_marker_tip) {
  return T_effector_marker * T_marker_tip;
}

Eigen::Isometry3d paper_servo_command(const Eigen::Isometry3d& T_base_effector,
                                      const Eigen::Isometry3d& T_effector_marker,
                                      const Eigen::Isometry3d& T_marker_tip,
                                      const Eigen::Isometry3d& T_tip_tip_desired,
                                      const Eigen::Isometry3d& T_marker_desired_tip_desired,
                                      const Eigen::Isometry3d& T_effector_desired_marker_desired) {
  return T_base_effector * T_effector_marker * T_marker_tip * T_tip_tip_desired *
         T_marker_desired_tip_desired.inverse(Eigen::Isometry) *
         T_effector_desired_marker_desired.inverse(Eigen::Isometry);
}

Eigen::Isometry3d kinematic_servo_command(const Eigen::Isometry3d& T_base_camera,
                                          const Eigen::Isometry3d& T_camera_tip_desired,
                                          const Eigen::Isometry3d& T_effector_tip) {
  return T_base_camera * T_camera_tip_desired * T_effector_tip.inverse(Eigen::Isometry);
}

}  // namespace endoscan::scan
