#pragma once
/// @file hand_eye.hpp
/// Eye-to-hand calibration of the probe marker: the camera is fixed, the marker rides on the
/// instrument. For every robot pose i the tracker sees
///     T_C^M_i = T_C^B * T_B^E_i * T_E^M      (C camera, B PSM1_base, E end effector, M marker)
/// and solve_hand_eye() recovers T_E^M (Tsai-Lenz) and T_C^B from a set of such pairs.
/// Poses are Eigen::Isometry3d in metres; T_a_b maps coordinates in frame b into frame a.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace endoscan::marker {

/// One calibration pose: the arm's nominal kinematics (/PSM1/measured_cp) and the tracked
/// marker, taken while the arm stands still.
struct HandEyeSample {
  Eigen::Isometry3d T_base_ee = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_camera_marker = Eigen::Isometry3d::Identity();
};

/// The solved calibration and how well it explains its own samples: the residuals compare
/// T_C^B * T_B^E_i * T_E^M with T_C^M_i (RMS over the samples), so they hold tracker noise and
/// the arm's kinematic error together.
struct HandEyeResult {
  Eigen::Isometry3d T_ee_marker = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_camera_base = Eigen::Isometry3d::Identity();
  int samples = 0;
  double residual_trans_mm_rms = 0.0;
  double residual_rot_deg_rms = 0.0;
};

/// How much motion the samples must contain before Tsai-Lenz is trusted.
struct HandEyeOptions {
  /// Some end-effector rotation relative to the first sample must exceed this (default 2 deg);
  /// below it the rotation axes are noise and the solve is meaningless.
  double min_rotation_deg = 2.0;
  /// The rotation axes (relative to the first sample) must spread by at least this much
  /// (default 10 deg); rotations about one axis leave T_E^M's translation along it unknown.
  double min_axis_spread_deg = 10.0;
  /// The end effector and the marker turn by the same angle between two samples whatever
  /// T_E^M is; a larger disagreement (default 5 deg) means a marker pose that does not belong
  /// to its robot pose (stale tracking, a wrong marker, a moving camera).
  double max_angle_mismatch_deg = 5.0;
};

/// Solves T_E^M with cv::calibrateHandEye (CALIB_HAND_EYE_TSAI) and T_C^B as the chordal mean
/// of the per-sample estimates. Rejects, saying what motion to add: fewer than 3 samples,
/// non-finite or non-rigid poses, too little rotation, rotations about one axis, and samples
/// whose robot and marker rotations disagree. `out` is written only on success.
core::Status solve_hand_eye(const std::vector<HandEyeSample>& samples, HandEyeResult* out,
                            const HandEyeOptions& options = {});

/// Where the calibration expects the tracker to see the marker when the arm is at T_B^E:
/// T_C^B * T_B^E * T_E^M.
Eigen::Isometry3d predict_camera_marker(const HandEyeResult& calibration,
                                        const Eigen::Isometry3d& T_base_ee);

}  // namespace endoscan::marker
