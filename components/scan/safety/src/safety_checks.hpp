#pragma once
/// @file safety_checks.hpp
/// The safety supervisor's checks: the scanning libraries' shared ones, with "safety" as the
/// owner named in range messages.

#include "endoscan/scan/checks.hpp"

namespace endoscan::scan::safety_detail {

using detail::fixed;
using detail::kDegToRad;
using detail::kMmToM;
using detail::kMsToNs;
using detail::kPi;
using detail::ms;
using detail::rigid_pose_problem;

/// Ok if lo <= value <= hi (and finite); otherwise "safety: <field> = v is outside lo-hi unit".
inline core::Status check_range(const char* field, double value, double lo, double hi,
                                const char* unit) {
  return detail::check_range("safety", field, value, lo, hi, unit);
}

}  // namespace endoscan::scan::safety_detail
