#pragma once
/// @file pose_interpolation.hpp
/// Interpolation of rigid poses the way the planner builds its paths: lerp of translation,
/// slerp of rotation.

#include <Eigen/Geometry>

namespace endoscan::scan {

/// The pose a fraction s of the way from `from` to `to`: translation (1-s)·t_from + s·t_to,
/// rotation slerp(q_from, q_to, s) along the shorter arc. s = 0 gives `from`, s = 1 `to`
/// (exactly); s outside [0, 1] extrapolates. The inputs must be rigid.
Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to,
                                   double s);

/// The fraction s of a relative pose: translation s·t, rotation by s·angle about the same axis
/// (interpolate_pose from the identity). Used for the servo gain.
Eigen::Isometry3d scale_pose(const Eigen::Isometry3d& delta, double s);

}  // namespace endoscan::scan
