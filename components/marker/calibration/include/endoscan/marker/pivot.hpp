#pragma once
/// @file pivot.hpp
/// Pivot calibration of the probe tip: the tip rests in a divot (or the robot pivots about it)
/// while the instrument turns, so one point fixed in M is also fixed in C:
///     R_i * p_M + t_i = p_C     for every tracked pose T_C^M_i = (R_i, t_i).
/// solve_pivot() solves the stacked system [R_i  -I][p_M; p_C] = -t_i by least squares.

#include "endoscan/core/status.hpp"
#include "endoscan/marker/hand_eye.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace endoscan::marker {

/// The pivot solution: the tip in the marker frame, the pivot point in the camera frame and
/// the distances (mm) between the pivot and each pose's tip R_i * p_M + t_i.
struct PivotResult {
  Eigen::Vector3d tip_in_marker_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d pivot_in_camera_m = Eigen::Vector3d::Zero();
  double residual_mm_rms = 0.0;
  double residual_mm_max = 0.0;
  int samples = 0;
};

/// How much the instrument must turn before the pivot system is well conditioned.
struct PivotOptions {
  /// The largest rotation between two poses must reach this (default 10 deg); the tip error
  /// grows like noise / sin(spread), so a smaller spread is rejected as ill-conditioned.
  double min_spread_deg = 10.0;
  /// Rotation axes must spread by at least this much (default 10 deg): turning about one axis
  /// leaves the tip's position along that axis undetermined.
  double min_axis_spread_deg = 10.0;
};

/// Least-squares pivot (Eigen column-pivoting QR). Rejects fewer than 4 poses, non-finite or
/// non-rigid poses, an angular spread below options.min_spread_deg and rotations about a
/// single axis, saying what to change. `out` is written only on success.
core::Status solve_pivot(const std::vector<Eigen::Isometry3d>& T_camera_marker, PivotResult* out,
                         const PivotOptions& options = {});

/// T_M^D for the marker tracker: translation = the pivot's tip in M, rotation
/// R_M^D = (R_E^M)^-1 * R_ee_tip, where R_ee_tip is the tool's nominal tip orientation in E
/// (the probe is held along z_E, so usually identity: the probe looks along +z_D = +z_E).
Eigen::Isometry3d probe_tip_transform(const HandEyeResult& hand_eye,
                                      const Eigen::Matrix3d& R_ee_tip, const PivotResult& pivot);

/// R_M^D of the probe adapter as designed: the printed face on the probe's -y_D side, x_M = -x_D,
/// y_M back up the probe (-z_D), z_M = -y_D, then the face turned by `face_tilt_rad` about x_M
/// toward -z_D (the sim's instrument.marker_tilt_deg, 40 deg by default). The adapter clamps the
/// probe, so the probe's axis in M is the adapter's bore, held by a printed part to a fraction of
/// a degree; the hand-eye route above inherits the grasp's and the arm's rotation errors instead
/// (4 deg on the sim). Only the probe's depth in the bore varies between mountings: the pivot.
Eigen::Matrix3d adapter_rotation_marker_tip(double face_tilt_rad);

/// T_M^D from a known rotation (adapter_rotation_marker_tip) and the pivot's tip in M.
Eigen::Isometry3d probe_tip_transform(const Eigen::Matrix3d& R_marker_tip, const PivotResult& pivot);

}  // namespace endoscan::marker
