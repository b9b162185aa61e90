#pragma once
/// @file option_checks.hpp
/// Option and input checks shared by the planners (private to the library).

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <string>

namespace endoscan::scan::detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

/// Ok if lo <= value <= hi (and finite); otherwise "<owner>: <field> = v is outside lo-hi unit".
core::Status check_range(const char* owner, const char* field, double value, double lo, double hi,
                         const char* unit);

/// Empty if the pose is finite and its linear part a proper rotation (within 1e-6),
/// otherwise what is wrong with it.
std::string rigid_pose_problem(const Eigen::Isometry3d& pose);

/// Angle of a rotation matrix in degrees, in [0, 180].
double rotation_angle_deg(const Eigen::Matrix3d& rotation);

/// The value with `decimals` decimals, for messages.
std::string fixed(double value, int decimals = 2);

}  // namespace endoscan::scan::detail
