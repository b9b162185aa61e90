#pragma once
/// @file coverage.hpp
/// How much of a scan region the pCLE field of view sweeps, and the largest hole left.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/local_trajectory.hpp"

#include <Eigen/Core>

#include <vector>

namespace endoscan::scan {

/// The scanned region on the tangent plane, centred at the start position.
enum class RegionShape {
  kDisc,    ///< diameter width (the spiral's region)
  kSquare,  ///< width x width, sides along x_D, y_D (the raster's region)
};

/// The field of view and the grid the region is evaluated on.
struct CoverageOptions {
  double fov_um = 240.0;  ///< diameter of the imaged disc (default 240 um, range 1-5000)
  double cell_um = 5.0;   ///< grid cell (default 5 um, range 0.5-100)
};

core::Status validate(const CoverageOptions& options);

/// Cells are counted by their centres; a cell is covered when some position is within fov/2.
struct CoverageResult {
  double covered_fraction = 0.0;  ///< covered region cells / region cells
  int region_cells = 0;
  int uncovered_cells = 0;
  int gap_count = 0;  ///< 4-connected groups of uncovered cells
  /// Width of the widest gap: the diameter of the largest disc that fits in it (to a cell),
  /// from the distance transform; a thin sliver between views is a few um, not its length.
  double largest_gap_um = 0.0;
  double largest_gap_area_um2 = 0.0;  ///< area of the largest gap
};

/// Coverage of the region (width_mm across) by views centred at positions_m (tangent plane,
/// metres). The probe images between waypoints too; counting only the waypoints is the
/// conservative side. Errors: bad options or width, non-finite positions.
core::Status compute_coverage(const std::vector<Eigen::Vector2d>& positions_m, RegionShape shape,
                              double width_mm, const CoverageOptions& options, CoverageResult* out);

/// Where to look again so that the gaps close: greedily the gap cell farthest from everything
/// covered (the middle of the widest gap), counted as covered within view_radius_um of it,
/// then the next, until no gap is left or max_views are chosen; in the order chosen, widest
/// gap first. A view radius under fov/2 leaves overlap for the error of the position the
/// probe will really have. Empty when the region is covered. Errors: as compute_coverage,
/// and a view radius outside (0, fov/2] or max_views < 1.
core::Status plan_gap_views(const std::vector<Eigen::Vector2d>& positions_m, RegionShape shape, double width_mm,
                            const CoverageOptions& options, double view_radius_um, int max_views,
                            std::vector<Eigen::Vector2d>* views_m);

/// `points` reordered into a path from `start` that always goes to the nearest point not yet
/// visited (a short path through a few dozen gap views, not the shortest).
std::vector<Eigen::Vector2d> nearest_first(const Eigen::Vector2d& start, std::vector<Eigen::Vector2d> points);

/// Coverage of a local trajectory's own region: a disc for the spiral, a square for the raster.
core::Status compute_coverage(const std::vector<Waypoint>& local,
                              const LocalTrajectoryOptions& plan, const CoverageOptions& options,
                              CoverageResult* out);

}  // namespace endoscan::scan
