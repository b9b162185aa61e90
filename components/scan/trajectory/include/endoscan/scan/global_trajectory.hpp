#pragma once
/// @file global_trajectory.hpp
/// The global trajectory: from the standby pose to the start pose of a local scan.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/waypoint.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace endoscan::scan {

/// Spacing of the global waypoints and the approach above the surface.
struct GlobalTrajectoryOptions {
  /// Largest translation between consecutive waypoints (default 0.5 mm, range 0.01-50).
  double step_mm = 0.5;
  /// Largest rotation between consecutive waypoints (default 1 deg, range 0.01-45).
  /// Each segment takes whichever of the two limits needs more steps.
  double step_deg = 1.0;
  /// The approach pose is the start pose lifted this far along the outward normal; the last
  /// segment descends along the normal at the start orientation, so the probe meets the
  /// tissue head-on (default 5 mm, range 0-100; 0: straight from standby to start).
  double hover_mm = 5.0;
};

core::Status validate(const GlobalTrajectoryOptions& options);

/// The start pose lifted hover_mm back along -z_D (out of the tissue, toward the camera).
Eigen::Isometry3d approach_pose(const Eigen::Isometry3d& T_camera_start, double hover_mm);

/// Standby -> approach (Pattern::kTransfer: lerp of translation, slerp of rotation) ->
/// start (Pattern::kApproach: translation along the normal only). The first waypoint is the
/// standby pose, the last the start pose, consecutive ones at most step_mm and step_deg apart.
/// Errors: bad options, non-rigid or non-finite poses. `out` is written only on success.
core::Status plan_global_trajectory(const Eigen::Isometry3d& T_camera_standby,
                                    const Eigen::Isometry3d& T_camera_start,
                                    const GlobalTrajectoryOptions& options,
                                    std::vector<Waypoint>* out);

}  // namespace endoscan::scan
