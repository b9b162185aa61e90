#pragma once
/// @file rotation_checks.hpp
/// Input checks shared by the hand-eye and pivot solvers (private to the library).

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace endoscan::marker::detail {

/// Empty if the pose is finite and its linear part a proper rotation (within 1e-6),
/// otherwise what is wrong with it.
std::string rigid_pose_problem(const Eigen::Isometry3d& pose);

/// Angle of a rotation matrix in degrees, in [0, 180].
double rotation_angle_deg(const Eigen::Matrix3d& rotation);

/// How a set of rotations spreads: the largest angle between two of them, and how far apart
/// (sign-free, in degrees) the axes of the relative rotations from one end of that pair lie.
/// Relative rotations below half of `min_angle_deg` are left out of the axes: their axes are
/// mostly noise.
struct RotationSpread {
  double max_angle_deg = 0.0;
  double axis_spread_deg = 0.0;
};

RotationSpread rotation_spread(const std::vector<Eigen::Matrix3d>& rotations, double min_angle_deg);

/// The value with two decimals, for messages.
std::string fixed(double value);

/// Projects a 3x3 matrix onto the nearest rotation (SVD, Frobenius norm).
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& matrix);

}  // namespace endoscan::marker::detail
