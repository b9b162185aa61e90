#pragma once
/// @file servo_checks.hpp
/// The servo library's checks: the scanning libraries' shared ones, and check_rigid, which
/// names the pose in a Status.

#include "endoscan/scan/checks.hpp"

namespace endoscan::scan::servo_detail {

using detail::check_range;
using detail::fixed;
using detail::kDegToRad;
using detail::kMmToM;
using detail::kPi;
using detail::rotation_angle_deg;

/// Ok if the pose is rigid (detail::rigid_pose_problem); otherwise "<owner>: <name> <problem>".
core::Status check_rigid(const char* owner, const char* name, const Eigen::Isometry3d& pose);

}  // namespace endoscan::scan::servo_detail
