#pragma once
/// @file pose_errors.hpp
/// Pose accuracy figures as the paper's Table III reports them: mean absolute error, standard
/// deviation and RMSE of the translation (mm) and rotation (deg) errors of estimated poses
/// against ground truth.

#include <Eigen/Geometry>

#include <vector>

namespace endoscan::marker {

/// Error statistics over `count` pose pairs. The standard deviation is the population one
/// (so rmse^2 = mae^2 + std^2). All figures are NaN and count is 0 when there are no pairs
/// or the two lists differ in length (a mismatch is a caller bug, never averaged over).
struct PoseErrorStats {
  double trans_mm_mae = 0.0;
  double trans_mm_std = 0.0;
  double trans_mm_rmse = 0.0;
  double rot_deg_mae = 0.0;
  double rot_deg_std = 0.0;
  double rot_deg_rmse = 0.0;
  int count = 0;
};

PoseErrorStats pose_error_stats(const std::vector<Eigen::Isometry3d>& estimated,
                                const std::vector<Eigen::Isometry3d>& truth);

/// Distance between the two origins, in millimetres.
double translation_error_mm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);
/// Angle of R_a^T * R_b in degrees, in [0, 180].
double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

}  // namespace endoscan::marker
