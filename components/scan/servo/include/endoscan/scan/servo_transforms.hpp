#pragma once
/// @file servo_transforms.hpp
/// The servo formulas of the paper, unchecked, one function each (ServoLaw validates their
/// inputs and applies the gain).
///
/// Frames (ARCHITECTURE.md section 4): B PSM1_base, E the end effector (PSM1), M the marker,
/// D the probe tip, C the left camera; starred frames are where they should be after the
/// command. T_X^Y maps coordinates in Y to X (the pose of Y in X); in code T_x_y.
///
/// Visual servoing (VS), the paper's formula:
///   T_B^E* = T_B^E · T_E^M · T_M^D · T_D^D* · (T_M*^D*)^-1 · (T_E*^M*)^-1
/// with, from what the servo knows:
///   T_D^D*   = (T_C^D)^-1 · T_C^D*  the desired tip pose in the current tip frame, from the
///              filtered camera pose T_C^D and the waypoint T_C^D* (both in the camera frame;
///              T_C^D* = T_C^D · T_D^D* by construction);
///   T_M*^D*  = T_M^D and T_E*^M* = T_E^M: the tool is rigid, the marker and the tip do not
///              move relative to the end effector when the robot moves.
/// So T_B^E* = T_B^E · T_E^D · T_D^D* · (T_E^D)^-1 with T_E^D = T_E^M · T_M^D: the tip's
/// correction measured by the camera, carried to the end effector through the rigid tool.
/// T_B^E is measured_cp; errors in the robot's kinematics enter only through how it carries
/// out a relative motion, so the loop converges where the camera sees the tip on the waypoint.
///
/// Kinematics only (KM), for comparison: T_B^E* = T_B^C · T_C^D* · (T_E^D)^-1, with T_B^C (the
/// camera in the base frame) from the hand-eye calibration and no camera feedback, so every
/// kinematic and calibration error reaches the tip unchanged.

#include <Eigen/Geometry>

namespace endoscan::scan {

/// T_D^D* = (T_C^D)^-1 · T_C^D*.
Eigen::Isometry3d tip_correction(const Eigen::Isometry3d& T_camera_tip,
                                 const Eigen::Isometry3d& T_camera_tip_desired);

/// T_E^D = T_E^M · T_M^D.
Eigen::Isometry3d effector_tip(const Eigen::Isometry3d& T_effector_marker,
                               const Eigen::Isometry3d& T_marker_tip);

/// The paper's formula term by term, with the starred calibrations as separate arguments.
Eigen::Isometry3d paper_servo_command(const Eigen::Isometry3d& T_base_effector,
                                      const Eigen::Isometry3d& T_effector_marker,
                                      const Eigen::Isometry3d& T_marker_tip,
                                      const Eigen::Isometry3d& T_tip_tip_desired,
                                      const Eigen::Isometry3d& T_marker_desired_tip_desired,
                                      const Eigen::Isometry3d& T_effector_desired_marker_desired);

/// KM: T_B^E* = T_B^C · T_C^D* · (T_E^D)^-1.
Eigen::Isometry3d kinematic_servo_command(const Eigen::Isometry3d& T_base_camera,
                                          const Eigen::Isometry3d& T_camera_tip_desired,
                                          const Eigen::Isometry3d& T_effector_tip);

}  // namespace endoscan::scan
