#pragma once
/// @file motion_limiter.hpp
/// The geometric part of the safety supervisor: a command brought within the step, workspace
/// and penetration limits.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/safety_options.hpp"

#include <Eigen/Geometry>

#include <optional>
#include <string>

namespace endoscan::scan {

/// What MotionLimiter::limit() made of a target pose.
struct LimitedMotion {
  bool feasible = false;  ///< false: no pose within the limits; send nothing
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< T_B^E to send when feasible
  bool step_translation = false;  ///< the translation was shortened to max_step_mm
  bool step_rotation = false;     ///< the rotation was shortened to max_step_deg
  bool workspace = false;         ///< the tip was outside the box
  bool penetration = false;       ///< the tip was deeper than max_penetration_mm
  std::string detail;             ///< what was limited, with the numbers
};

/// Brings a target end-effector pose T_B^E within the limits relative to a reference pose
/// (the last command sent, or the measured pose). Rotation first: a relative rotation larger
/// than max_step_deg is cut to that angle about the same axis. Then, with that rotation, the
/// tip (T_B^E T_E^D) is projected exactly onto the region's box intersected with the
/// half-space above the penetration limit (the nearest such point, so a tangential motion
/// keeps sliding along a wall instead of stalling), and the end-effector moves from the
/// reference toward that point, stopped at max_step_mm and at the first limit the straight
/// line would cross. As the allowed tip positions are convex, the result respects every
/// limit even when the reference itself was outside (if any point of that line is allowed).
/// If no step is allowed because the turn swings the tip out (near a wall or the depth
/// limit), the turn is cut further, to the largest fraction that leaves one; infeasible only
/// when even no turn does (a reference outside and out of reach). Without a region only the
/// step limits apply. Deterministic; no state beyond the limits.
class MotionLimiter {
 public:
  /// Validates and takes the limits; keeps the region (re-checked against the new depth).
  core::Status configure(const SafetyOptions& options);
  /// Validates and takes a region; an error too if the whole box lies deeper than the limit.
  core::Status set_region(const SafetyRegion& region);
  void clear_region() { region_.reset(); }
  bool has_region() const { return region_.has_value(); }

  /// `reference` and `target` must be rigid and finite (the supervisor checks).
  LimitedMotion limit(const Eigen::Isometry3d& reference, const Eigen::Isometry3d& target) const;

  /// The tip position of an end-effector pose, m.
  Eigen::Vector3d tip_of(const Eigen::Isometry3d& T_base_ee) const;

 private:
  /// The region in the box frame: |q_i| <= half_m_i and a.q <= b for the depth limit.
  struct BoxRegion {
    Eigen::Isometry3d T_box_base;
    Eigen::Vector3d half_m;
    Eigen::Vector3d a;  ///< inward normal in the box frame
    double b = 0.0;     ///< depth limit in the box frame
    std::string id;
  };
  struct Segment;

  static core::Status make_region(const SafetyRegion& region, double max_penetration_m,
                                  BoxRegion* out);
  bool translate(const Eigen::Isometry3d& reference, const Eigen::Vector3d& p_target,
                 const Eigen::Matrix3d& rotation, LimitedMotion* out) const;
  std::optional<LimitedMotion> cut_turn(const Eigen::Isometry3d& reference,
                                        const Eigen::Vector3d& p_target,
                                        const Eigen::AngleAxisd& turn) const;
  Eigen::Vector3d project_tip(const Eigen::Vector3d& q, LimitedMotion* out) const;
  bool clip(const Eigen::Vector3d& p_ref, const Eigen::Vector3d& p_goal,
            const Eigen::Matrix3d& rotation, Eigen::Vector3d* p_out, LimitedMotion* out) const;

  SafetyOptions options_;
  std::optional<BoxRegion> region_;
};

}  // namespace endoscan::scan
