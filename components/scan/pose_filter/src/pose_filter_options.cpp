#include "endoscan/scan/pose_filter_options.hpp"

#include <cmath>
#include <string>

namespace endoscan::scan {
namespace {

using core::Status;

/// low_open: the lower bound itself is excluded (variances must be positive).
Status check_range(const char* field, double value, double low, double high, bool low_open,
                   const char* unit_name) {
  const bool above = low_open ? value > low : value >= low;
  if (std::isfinite(value) && above && value <= high) return Status::ok();
  return Status::error(std::string("pose filter: ") + field + " must be in " +
                       (low_open ? "(" : "[") + std::to_string(low) + ", " +
                       std::to_string(high) + "] " + unit_name + ", got " +
                       std::to_string(value));
}

struct Bound {
  const char* field;
  double value;
  double low;
  double high;
  bool low_open;
  const char* unit_name;
};

}  // namespace

Status validate_pose_filter_options(const PoseFilterOptions& o) {
  const Bound bounds[] = {
      {"accel_psd_translation", o.accel_psd_translation, 0.0, 1.0, true, "m^2/s^3"},
      {"accel_psd_rotation", o.accel_psd_rotation, 0.0, 10.0, true, "rad^2/s^3"},
      {"camera_position_sd_m", o.camera_position_sd_m, 0.0, 0.1, true, "m"},
      {"camera_orientation_sd_rad", o.camera_orientation_sd_rad, 0.0, 1.0, true, "rad"},
      {"pcle_position_sd_m", o.pcle_position_sd_m, 0.0, 0.01, true, "m"},
      {"pcle_offset_initial_sd_m", o.pcle_offset_initial_sd_m, 0.0, 0.01, true, "m"},
      {"pcle_offset_psd", o.pcle_offset_psd, 0.0, 1e-6, true, "m^2/s"},
      {"pcle_gate_sigma", o.pcle_gate_sigma, 0.0, 1000.0, false, "(standard deviations)"},
      {"initial_velocity_sd_mps", o.initial_velocity_sd_mps, 0.0, 1.0, true, "m/s"},
      {"initial_rate_sd_radps", o.initial_rate_sd_radps, 0.0, 10.0, true, "rad/s"},
      {"window_s", o.window_s, 0.01, 5.0, false, "s"},
      {"pair_tolerance_s", o.pair_tolerance_s, 0.0, 0.05, false, "s"},
      {"max_prediction_s", o.max_prediction_s, 0.0, 10.0, true, "s"},
  };
  for (const Bound& b : bounds) {
    if (Status s = check_range(b.field, b.value, b.low, b.high, b.low_open, b.unit_name); !s) {
      return s;
    }
  }
  if (o.fusion != FusionMode::kSequential && o.fusion != FusionMode::kAveraged) {
    return Status::error("pose filter: fusion must be sequential or averaged");
  }
  return Status::ok();
}

}  // namespace endoscan::scan
