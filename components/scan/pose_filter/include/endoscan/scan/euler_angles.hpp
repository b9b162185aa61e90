#pragma once
/// @file euler_angles.hpp
/// The filter's orientation convention: ROS's fixed-axis roll, pitch, yaw (rotations about
/// the fixed X, then Y, then Z axes), R = Rz(yaw) Ry(pitch) Rx(roll), the convention of the
/// rotation block of geometry_msgs/PoseWithCovariance.

#include <Eigen/Geometry>

namespace endoscan::scan {

/// Angle wrapped to [-pi, pi].
double wrap_angle(double angle_rad);

/// Each component wrapped to [-pi, pi].
Eigen::Vector3d wrap_angles(const Eigen::Vector3d& angles_rad);

/// (roll, pitch, yaw) of a unit quaternion, pitch in [-pi/2, pi/2]. Of the two angle triples
/// that give the same rotation, returns the one nearest to near_rpy (wrapped distance), so that
/// a measurement converted next to the filter's prediction never jumps by pi near gimbal lock.
Eigen::Vector3d rpy_from_quaternion(const Eigen::Quaterniond& q,
                                    const Eigen::Vector3d& near_rpy = Eigen::Vector3d::Zero());

/// The unit quaternion of R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Quaterniond quaternion_from_rpy(const Eigen::Vector3d& rpy_rad);

}  // namespace endoscan::scan
