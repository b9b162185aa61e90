#pragma once
/// @file geometry.hpp
/// Frames and poses of the simulated world (see ARCHITECTURE.md §4).
///
/// All lengths are metres and angles radians, as on the wire, except where a name says
/// otherwise (`_mm`, `_um`). A pose `T_a_b` maps coordinates in frame b into frame a
/// (T_C^D is written `T_camera_tip`).
/// - camera (C): the left camera's optical frame: x right, y down, z forward (into the scene).
/// - tissue (T): origin at the centre of the tissue patch; the surface is z = h(x, y); +z points
///   out of the tissue (toward the camera).
/// - PSM1_base (B), PSM1 end effector (E), marker (M), probe_tip (D): the probe looks along
///   +z of D; the tip is D's origin.

#include <Eigen/Geometry>

namespace endoscan::sim {

using Pose = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;

/// A rotation taking +z onto `direction` (unit), with the remaining freedom fixed by `roll_rad`
/// about it; used to aim probes and cameras.
Eigen::Matrix3d rotation_aiming_z(const Vec3& direction, double roll_rad = 0.0);

}  // namespace endoscan::sim
