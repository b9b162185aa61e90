#pragma once
/// @file waypoint.hpp
/// One pose of a planned scan trajectory and the pattern it belongs to.

#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace endoscan::scan {

/// Which part of a scan a waypoint belongs to.
enum class Pattern {
  kTransfer,  ///< global trajectory: standby to the approach pose (lerp + slerp)
  kApproach,  ///< global trajectory: approach pose down the normal to the start pose
  kSpiral,    ///< local Archimedean spiral on the tangent plane
  kRaster,    ///< local raster on the tangent plane
};

const char* to_string(Pattern pattern);
/// "spiral" or "raster" (the local patterns a scan request may name); nullopt otherwise.
std::optional<Pattern> parse_scan_pattern(const std::string& name);

/// A planned pose of the probe tip. `pose` is T_C^D (camera <- probe_tip, metres); z_D points
/// into the tissue along the inward surface normal. Local waypoints also carry their position
/// on the tangent plane of the start pose (x_D, y_D, metres; the start position is (0, 0)).
struct Waypoint {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Pattern pattern = Pattern::kTransfer;
  int index = 0;              ///< position in its trajectory, from 0
  int row = -1;               ///< raster row from 0; -1 in its lead-in and turns and elsewhere
  bool in_region = false;     ///< inside the scanned region (counts for coverage)
  double arc_length_m = 0.0;  ///< path length from the trajectory's first waypoint
  Eigen::Vector2d plane_xy_m = Eigen::Vector2d::Zero();  ///< tangent-plane position (local)
};

/// The tangent-plane positions of the waypoints, for the coverage helper.
std::vector<Eigen::Vector2d> plane_positions(const std::vector<Waypoint>& waypoints);

}  // namespace endoscan::scan
