#pragma once
/// @file safety_checks.hpp
/// Option and input checks of the safety supervisor (private to the library). Its own
/// namespace, so that linking it beside endoscan_trajectory's helpers cannot clash.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>

namespace endoscan::scan::safety_detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kMmToM = 1e-3;
constexpr double kMsToNs = 1e6;

/// Ok if lo <= value <= hi (and finite); otherwise "safety: <field> = v is outside lo-hi unit".
core::Status check_range(const char* field, double value, double lo, double hi,
                         const char* unit);

/// Empty if the pose is finite and its linear part a proper rotation (within 1e-6),
/// otherwise what is wrong with it.
std::string rigid_pose_problem(const Eigen::Isometry3d& pose);

/// The value with `decimals` decimals, for messages.
std::string fixed(double value, int decimals = 2);

/// A duration in ns as milliseconds with one decimal, for messages.
std::string ms(std::int64_t duration_ns);

}  // namespace endoscan::scan::safety_detail
