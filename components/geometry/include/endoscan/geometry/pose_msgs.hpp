#pragma once
/// @file pose_msgs.hpp
/// Eigen rigid transforms as ROS geometry_msgs and back (metres, unit quaternions), and the
/// 6x6 pose covariance in ROS's layout (x, y, z, then rotation about x, y, z; row-major).

#include "endoscan/core/status.hpp"

#include <endoscan/msgs.hpp>

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace endoscan::geometry {

using Covariance6d = Eigen::Matrix<double, 6, 6>;

geometry_msgs::msg::Pose to_pose_msg(const Eigen::Isometry3d& pose);
geometry_msgs::msg::PoseStamped to_pose_stamped(const Eigen::Isometry3d& pose, std::int64_t stamp_ns,
                                                const std::string& frame_id);
geometry_msgs::msg::PoseWithCovarianceStamped to_pose_with_covariance_stamped(
    const Eigen::Isometry3d& pose, const Covariance6d& covariance, std::int64_t stamp_ns,
    const std::string& frame_id);

/// The pose a message holds. Rejects (error Status, `out` untouched) a position or quaternion
/// with NaN or infinity, and a quaternion whose norm is off 1 by more than
/// `quaternion_tolerance` (a sender's bug, not rounding); a small deviation is normalised.
core::Status from_pose_msg(const geometry_msgs::msg::Pose& msg, Eigen::Isometry3d* out,
                           double quaternion_tolerance = 1e-3);

/// The poses of a nav_msgs/Path and, if `stamps_ns` is given, each pose's stamp. Any pose
/// from_pose_msg() rejects fails the whole path, naming its index; the outputs are then empty.
core::Status from_path_msg(const nav_msgs::msg::Path& msg, std::vector<Eigen::Isometry3d>* poses,
                           std::vector<std::int64_t>* stamps_ns = nullptr);

/// A pose given as 7 numbers, x y z (m) qx qy qz qw (a parameter such as `standby_pose`):
/// checked as from_pose_msg() checks a message. Errors say what is wrong; `out` untouched.
core::Status pose_from_xyz_quaternion(const std::vector<double>& values, Eigen::Isometry3d* out);

/// The covariance of T * X for a constant X, given T's covariance, both in ROS's convention:
/// position error in the parent frame and rotation error as a small rotation about the parent
/// frame's axes. Moving the point of interest by X shifts position error by the lever arm.
Covariance6d compose_covariance(const Eigen::Isometry3d& T, const Covariance6d& covariance_T,
                                const Eigen::Isometry3d& X);

}  // namespace endoscan::geometry
