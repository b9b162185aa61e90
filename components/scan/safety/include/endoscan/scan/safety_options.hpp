#pragma once
/// @file safety_options.hpp
/// Limits of the safety supervisor and the scan region it guards, with documented units,
/// defaults and ranges. Poses are in the PSM base frame (PSM1_base, B), metres.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <string>

namespace endoscan::scan {

/// What the supervisor does with a command whose tool tip lies outside the workspace box.
enum class BoxPolicy {
  /// Move the tip onto the box (the nearest point that also respects the penetration limit)
  /// and send that: the probe slides along the wall instead of stalling. Default.
  kClamp,
  /// Send nothing (hold) and report; for setups where leaving the box means a planning bug.
  kHold,
};

/// Per-command limits and watchdog timeouts. validate() gives each field's range.
struct SafetyOptions {
  /// Largest translation of the end-effector (T_B^E's origin) per command, mm, 0.001-20.
  /// At 100 Hz the default allows 100 mm/s, well above a scan's 1-10 mm/s.
  double max_step_mm = 1.0;
  /// Largest rotation of the end-effector per command, deg, 0.001-45.
  double max_step_deg = 2.0;
  /// Deepest the tool tip may go below the region's surface along its inward normal, mm,
  /// 0-20. Some depth is needed: contact must hold despite the reconstruction's offset.
  double max_penetration_mm = 2.0;
  /// See BoxPolicy.
  BoxPolicy outside_box = BoxPolicy::kClamp;
  /// T_E^D: the probe tip in the end-effector frame (rigid). The box and the penetration
  /// limit apply to the tip, the step limits to the end-effector.
  Eigen::Isometry3d T_ee_tip = Eigen::Isometry3d::Identity();
  /// Hold when /probe/pose is older than pose_timeout_ms (1-10000). Off for kinematics-only.
  bool watch_pose = true;
  double pose_timeout_ms = 100.0;  ///< 8 periods of the 80 Hz filter output
  /// Hold when tracking has not been ok for tracking_timeout_ms (1-10000): lost, or no
  /// report. Off for kinematics-only.
  bool watch_tracking = true;
  double tracking_timeout_ms = 200.0;  ///< 5 frames of the 25 Hz camera
  /// Hold when measured_cp is older than this, ms, 1-10000 (5 periods at 100 Hz). Always on:
  /// measured_cp is the reference for the step limits after any pause.
  double measured_cp_timeout_ms = 50.0;
  /// Hold when a command is older than this at check(), ms, 1-10000.
  double command_timeout_ms = 100.0;
};

/// The region being scanned, in the base frame: a box around it for the tool tip and the
/// surface plane below which the tip may go at most max_penetration_mm.
struct SafetyRegion {
  std::string id;  ///< for messages
  /// Box centre and axes: T_B^box.
  Eigen::Isometry3d T_base_box = Eigen::Isometry3d::Identity();
  /// Half extents along the box's x, y, z, mm, each 0.01-500.
  Eigen::Vector3d half_extents_mm = Eigen::Vector3d::Constant(10.0);
  /// A point on the surface (the scan's start point), m.
  Eigen::Vector3d surface_point_m = Eigen::Vector3d::Zero();
  /// Normal into the tissue (z_D of the start pose); normalised on use, must not be zero.
  Eigen::Vector3d inward_normal = Eigen::Vector3d::UnitZ();
};

/// Ok, or an error naming the field, its value and the allowed range.
core::Status validate(const SafetyOptions& options);
/// Ok, or an error naming the field. Does not check the box against the depth limit (the
/// supervisor does, in set_region()).
core::Status validate(const SafetyRegion& region);

}  // namespace endoscan::scan
