#include "endoscan/scan/safety_options.hpp"

#include "safety_checks.hpp"

#include <string>

namespace endoscan::scan {

using core::Status;
using safety_detail::check_range;

namespace {

Status validate_timeouts(const SafetyOptions& o) {
  if (Status s = check_range("pose_timeout_ms", o.pose_timeout_ms, 1.0, 1e4, "ms"); !s) return s;
  if (Status s = check_range("tracking_timeout_ms", o.tracking_timeout_ms, 1.0, 1e4, "ms"); !s) {
    return s;
  }
  if (Status s = check_range("measured_cp_timeout_ms", o.measured_cp_timeout_ms, 1.0, 1e4, "ms");
      !s) {
    return s;
  }
  return check_range("command_timeout_ms", o.command_timeout_ms, 1.0, 1e4, "ms");
}

}  // namespace

Status validate(const SafetyOptions& o) {
  if (Status s = check_range("max_step_mm", o.max_step_mm, 0.001, 20.0, "mm"); !s) return s;
  if (Status s = check_range("max_step_deg", o.max_step_deg, 0.001, 45.0, "deg"); !s) return s;
  if (Status s = check_range("max_penetration_mm", o.max_penetration_mm, 0.0, 20.0, "mm"); !s) {
    return s;
  }
  if (o.outside_box != BoxPolicy::kClamp && o.outside_box != BoxPolicy::kHold) {
    return Status::error("safety: outside_box must be clamp or hold");
  }
  if (std::string p = safety_detail::rigid_pose_problem(o.T_ee_tip); !p.empty()) {
    return Status::error("safety: T_ee_tip " + p);
  }
  return validate_timeouts(o);
}

Status validate(const SafetyRegion& r) {
  if (std::string p = safety_detail::rigid_pose_problem(r.T_base_box); !p.empty()) {
    return Status::error("safety: region '" + r.id + "': T_base_box " + p);
  }
  static const char* const kExtentNames[3] = {"half_extents_mm.x", "half_extents_mm.y",
                                              "half_extents_mm.z"};
  for (int i = 0; i < 3; ++i) {
    if (Status s = check_range(kExtentNames[i], r.half_extents_mm[i], 0.01, 500.0, "mm"); !s) {
      return s;
    }
  }
  if (!r.surface_point_m.allFinite()) {
    return Status::error("safety: region '" + r.id + "': surface_point_m is not finite");
  }
  if (!r.inward_normal.allFinite() || r.inward_normal.norm() < 1e-9) {
    return Status::error("safety: region '" + r.id +
                         "': inward_normal is zero or not finite");
  }
  return Status::ok();
}

}  // namespace endoscan::scan
