#pragma once
/// @file checks.hpp
/// Option and input checks shared by the scanning libraries (trajectory, servo, safety).

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>

namespace endoscan::scan::detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kMmToM = 1e-3;
constexpr double kMsToNs = 1e6;

/// Ok if lo <= value <= hi (and finite); otherwise "<owner>: <field> = v is outside lo-hi unit",
/// the numbers with three decimals.
core::Status check_range(const char* owner, const char* field, double value, double lo, double hi,
                         const char* unit);

/// Empty if the pose is finite and its linear part a proper rotation (orthonormal within
/// 1e-6, determinant +1), otherwise what is wrong with it. 1e-6: far above the rounding of
/// poses built from quaternions or products of them, far below any scale or shear a wrong
/// calibration file would carry.
std::string rigid_pose_problem(const Eigen::Isometry3d& pose);

/// Angle of a rotation matrix in degrees, in [0, 180].
double rotation_angle_deg(const Eigen::Matrix3d& rotation);

/// The value with `decimals` decimals, for messages.
std::string fixed(double value, int decimals = 2);

/// A duration in ns as milliseconds with one decimal, for messages.
std::string ms(std::int64_t duration_ns);

}  // namespace endoscan::scan::detail
