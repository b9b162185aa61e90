#pragma once
/// @file pose_set.hpp
/// The end-effector poses the calibration commands move the robot through: a hand-eye set
/// (tilts, rolls and small offsets around a centre pose) and a pivot set (the same rotations
/// about a point fixed in the base frame). Both are deterministic for a seed.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace endoscan::marker {

/// Size and reach of a pose set. Every pose is the centre pose followed by, in E: an offset
/// of at most max_offset_mm (Euclidean norm), a tilt of z_E by at most max_tilt_deg about an
/// axis perpendicular to z_E, and a roll about the tilted z axis of at most max_roll_deg.
struct PoseSetOptions {
  int count = 12;            ///< poses, in [4, 200] (pivot needs 4, hand-eye 3)
  double max_tilt_deg = 20;  ///< in [5, 60]; tilts use 50-100 % of it
  double max_roll_deg = 30;  ///< in [0, 90]
  double max_offset_mm = 8;  ///< in [0, 50]; hand-eye set only (a pivot cannot translate)
  std::uint32_t seed = 1;    ///< same seed, same poses (std::mt19937's output is portable)
};

/// Empty (ok) or an error naming the field, its value and the allowed range.
core::Status validate_pose_set_options(const PoseSetOptions& options);

/// T_B^E poses around T_base_ee_centre for hand-eye calibration. Consecutive tilt axes step
/// by the golden angle (about 137.5 deg), so no two relative motions turn about parallel
/// axes and Tsai-Lenz stays well conditioned; rolls alternate in sign. Returns an empty set
/// when validate_pose_set_options() rejects the options.
std::vector<Eigen::Isometry3d> hand_eye_pose_set(const Eigen::Isometry3d& T_base_ee_centre,
                                                 const PoseSetOptions& options);

/// T_B^E poses that rotate the end effector about the point p_tip_ee_m (given in E at the
/// centre pose), so that point stays fixed in B: the robot pivots about the probe tip. Same
/// rotations as hand_eye_pose_set(); max_offset_mm is ignored. Empty on invalid options.
std::vector<Eigen::Isometry3d> pivot_pose_set(const Eigen::Isometry3d& T_base_ee_centre,
                                              const Eigen::Vector3d& p_tip_ee_m,
                                              const PoseSetOptions& options);

}  // namespace endoscan::marker
