#pragma once
/// @file servo_checks.hpp
/// Option and input checks of the servo library (private to it; a namespace of its own so
/// that it cannot clash with the planner's checks when both libraries are linked).

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <string>

namespace endoscan::scan::servo_detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kMmToM = 1e-3;

/// Ok if lo <= value <= hi (and finite); otherwise "<owner>: <field> = v is outside lo-hi unit".
core::Status check_range(const char* owner, const char* field, double value, double lo, double hi,
                         const char* unit);

/// Ok if the pose is finite and its linear part a proper rotation (orthonormal within 1e-6,
/// determinant +1); otherwise "<owner>: <name> ... <what is wrong>".
core::Status check_rigid(const char* owner, const char* name, const Eigen::Isometry3d& pose);

/// Angle of a rotation matrix in degrees, in [0, 180].
double rotation_angle_deg(const Eigen::Matrix3d& rotation);

/// The value with `decimals` decimals, for messages.
std::string fixed(double value, int decimals = 3);

}  // namespace endoscan::scan::servo_detail
