#pragma once
/// @file depth_checks.hpp
/// Range checks of the depth-servo library whose messages name the field (the scanning
/// libraries' style, without linking their Eigen-based checks).

#include "endoscan/core/status.hpp"

namespace endoscan::scan::depth_detail {

/// Ok if lo <= value <= hi (and finite); otherwise "<owner>: <field> = v is outside lo-hi unit".
core::Status check_range(const char* owner, const char* field, double value, double lo, double hi,
                         const char* unit);

}  // namespace endoscan::scan::depth_detail
