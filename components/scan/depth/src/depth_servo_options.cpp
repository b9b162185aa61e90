#include "endoscan/scan/depth_servo_options.hpp"

#include "depth_checks.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace endoscan::scan {
namespace depth_detail {

namespace {
std::string fixed3(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.3f", value);
  return buffer;
}
}  // namespace

core::Status check_range(const char* owner, const char* field, double value, double lo, double hi,
                         const char* unit) {
  if (std::isfinite(value) && value >= lo && value <= hi) return core::Status::ok();
  return core::Status::error(std::string(owner) + ": " + field + " = " + fixed3(value) +
                             " is outside " + fixed3(lo) + "-" + fixed3(hi) + " " + unit);
}

}  // namespace depth_detail

namespace {
constexpr const char* kOwner = "depth_servo";

struct RangeCheck {
  const char* field;
  double value;
  double lo;
  double hi;
  const char* unit;
};
}  // namespace

core::Status validate(const DepthServoOptions& o) {
  const RangeCheck checks[] = {
      {"target_indentation_um", o.target_indentation_um, 4.0, 45.0, "um"},
      {"approach_speed_mm_s", o.approach_speed_mm_s, 0.01, 5.0, "mm/s"},
      {"touch_speed_mm_s", o.touch_speed_mm_s, 0.005, o.approach_speed_mm_s, "mm/s"},
      {"max_speed_mm_s", o.max_speed_mm_s, 0.05, 20.0, "mm/s"},
      {"max_search_mm", o.max_search_mm, 0.05, 20.0, "mm"},
      {"depth_of_field_um", o.depth_of_field_um, 1.0, 500.0, "um"},
      {"depth_noise_um", o.depth_noise_um, 0.0, 50.0, "um"},
      {"detect_dn", o.detect_dn, 0.05, 100.0, "DN"},
      {"dither_hold_frames", static_cast<double>(o.dither_hold_frames), 1.0, 8.0, "frames"},
      {"arm_time_constant_s", o.arm_time_constant_s, 0.0, 0.5, "s"},
      {"frame_delay_frames", static_cast<double>(o.frame_delay_frames), 0.0, 4.0, "frames"},
      {"control_period_s", o.control_period_s, 0.0, 0.1, "s"},
      {"measured_gain", o.measured_gain, 0.0, 1.0, ""},
      {"edge_gap_um", o.edge_gap_um, -10.0, 10.0, "um"},
      {"plateau_dimming", o.plateau_dimming, 0.01, 0.5, ""},
      {"contact_dimming", o.contact_dimming, 0.05, 0.9, ""},
      {"surface_gain", o.surface_gain, 0.01, 1.0, ""},
      {"rate_gain", o.rate_gain, 0.0, 0.5, ""},
      {"lost_frames", static_cast<double>(o.lost_frames), 1.0, 80.0, "frames"},
      {"pressure_contrast_ratio", o.pressure_contrast_ratio, 0.5, 0.99, ""},
      {"jump_contrast_ratio", o.jump_contrast_ratio, 0.3, 0.98, ""},
      {"backoff_um", o.backoff_um, 5.0, 500.0, "um"},
  };
  for (const RangeCheck& c : checks) {
    if (core::Status s = depth_detail::check_range(kOwner, c.field, c.value, c.lo, c.hi, c.unit); !s) {
      return s;
    }
  }
  return core::Status::ok();
}

}  // namespace endoscan::scan
