#pragma once
/// @file local_trajectory.hpp
/// The local scan on the tangent plane of the start pose: the paper's Archimedean spiral and
/// raster, at the start orientation throughout.
///
/// Paper symbols: w the region's width (spiral: diameter), Δf the spacing of raster rows and
/// spiral rings (by default half the 240 um field of view, so neighbouring lines overlap by
/// half a view), Δl the spacing of consecutive points along the path.
/// Spiral: b = Δf / 2π, l_sp = b/2 · (w / 2b)^2, K = floor(l_sp / Δl),
///         θ_k = sqrt(2 k Δl / b), r_k = b θ_k, k = 0..K, (x, y) = r_k (cos θ_k, sin θ_k).
/// Raster: rows along x_D, Δf apart in y_D and centred on the region (w x w square), points Δl
///         apart along each row. Every row runs overshoot_mm beyond the region on BOTH ends
///         (the lead-in is where the probe loads to scanning speed, the lead-out where it
///         unloads), and the turn to the next row is a half circle of diameter Δf beyond the
///         overshoot, so the region itself is crossed only in straight, constant-speed lines.
///         The plan starts at the start position (the region's centre, where the global
///         trajectory ends) with a straight lead-in to the first row, Δl apart; the lead-in and
///         the turns have row = -1.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/waypoint.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace endoscan::scan {

/// The local pattern and its parameters.
struct LocalTrajectoryOptions {
  Pattern pattern = Pattern::kSpiral;  ///< kSpiral or kRaster
  double width_mm = 1.5;               ///< w (default 1.5 mm; the paper 1-2; range 0.2-5)
  double line_spacing_um = 120.0;      ///< Δf (default 120 um; range 1-2000, < w)
  double step_um = 20.0;               ///< Δl (default 20 um; range 0.5-500)
  double overshoot_mm = 0.2;           ///< raster lead-in/out (default 0.2 mm; range 0-2)
};

core::Status validate(const LocalTrajectoryOptions& options);

/// The spiral's derived quantities (metres), exactly the paper's formulas.
struct SpiralParameters {
  double b_m = 0.0;       ///< Δf / 2π
  double length_m = 0.0;  ///< l_sp = b/2 · (w / 2b)^2
  int last_index = 0;     ///< K = floor(l_sp / Δl)
};

SpiralParameters spiral_parameters(const LocalTrajectoryOptions& options);

/// The pattern's waypoints, posed on the tangent plane of T_camera_start (its x_D, y_D; the
/// orientation of the start pose throughout). Errors: bad options, a non-rigid start pose.
/// `out` is written only on success.
core::Status plan_local_trajectory(const Eigen::Isometry3d& T_camera_start,
                                   const LocalTrajectoryOptions& options,
                                   std::vector<Waypoint>* out);

}  // namespace endoscan::scan
