#include "endoscan/scan/coverage.hpp"

#include "option_checks.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::scan {
namespace {

using core::Status;

constexpr double kMmToUm = 1e3;
constexpr double kMToUm = 1e6;
/// "Infinite" squared distance of the distance transform (finite, so no inf - inf).
constexpr double kFar = 1e20;

/// The region's cells: centres at -w/2 + (i + 0.5) cell, in-region flags and covered flags.
class CellGrid {
 public:
  CellGrid(RegionShape shape, double width_um, double cell_um)
      : cell_um_(cell_um),
        half_um_(width_um / 2.0),
        n_(std::max(1, static_cast<int>(std::ceil(width_um / cell_um)))),
        region_(static_cast<std::size_t>(n_) * n_),
        covered_(region_.size(), false) {
    for (int j = 0; j < n_; ++j) {
      for (int i = 0; i < n_; ++i) {
        region_[index(i, j)] =
            shape == RegionShape::kSquare || std::hypot(centre_um(i), centre_um(j)) <= half_um_;
      }
    }
  }

  /// Marks the cells whose centres lie within radius_um of (x_um, y_um).
  void cover(double x_um, double y_um, double radius_um) {
    for (int j = first_cell(y_um - radius_um); j <= last_cell(y_um + radius_um); ++j) {
      for (int i = first_cell(x_um - radius_um); i <= last_cell(x_um + radius_um); ++i) {
        if (std::hypot(centre_um(i) - x_um, centre_um(j) - y_um) <= radius_um) {
          covered_[index(i, j)] = true;
        }
      }
    }
  }

  bool gap(int i, int j) const { return region_[index(i, j)] && !covered_[index(i, j)]; }
  Eigen::Vector2d centre_um(int i, int j) const { return {centre_um(i), centre_um(j)}; }
  bool in_region(int i, int j) const { return region_[index(i, j)]; }
  int size() const { return n_; }
  double cell_um() const { return cell_um_; }

 private:
  double centre_um(int i) const { return -half_um_ + (i + 0.5) * cell_um_; }
  int first_cell(double um) const {
    return std::max(0, static_cast<int>(std::floor((um + half_um_) / cell_um_)));
  }
  int last_cell(double um) const {
    return std::min(n_ - 1, static_cast<int>(std::ceil((um + half_um_) / cell_um_)));
  }
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * n_ + i; }

  double cell_um_;
  double half_um_;
  int n_;
  std::vector<bool> region_;
  std::vector<bool> covered_;
};

/// Squared distance transform in 1D (Felzenszwalb and Huttenlocher): the lower envelope of
/// the parabolas (q - p)^2 + f[p], out[q] = min_p (q - p)^2 + f[p], in O(n).
std::vector<double> distance_1d(const std::vector<double>& f) {
  const std::size_t n = f.size();
  std::vector<std::size_t> v(n);  // parabolas of the envelope
  std::vector<double> z(n + 1);   // where each takes over
  const auto meet = [&f](std::size_t q, std::size_t p) {
    const double dq = static_cast<double>(q);
    const double dp = static_cast<double>(p);
    return ((f[q] + dq * dq) - (f[p] + dp * dp)) / (2.0 * (dq - dp));
  };
  std::size_t k = 0;
  z[0] = -kFar;
  z[1] = kFar;
  for (std::size_t q = 1; q < n; ++q) {
    // |s| < kFar / 2, so the loop stops at k = 0 at the latest (z[0] = -kFar).
    double s = meet(q, v[k]);
    while (s <= z[k]) s = meet(q, v[--k]);
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kFar;
  }
  std::vector<double> out(n);
  k = 0;
  for (std::size_t q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<double>(q)) ++k;
    const double d = static_cast<double>(q) - static_cast<double>(v[k]);
    out[q] = d * d + f[v[k]];
  }
  return out;
}

/// Squared distance (cells) from every cell to the nearest cell that is not a gap (covered,
/// outside the region, or beyond the grid): a gap's width is where this peaks.
std::vector<double> gap_distances(const CellGrid& grid) {
  const int n = grid.size();
  const int m = n + 2;  // a border of non-gap cells around the grid
  std::vector<double> d(static_cast<std::size_t>(m) * m, 0.0);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      if (grid.gap(i, j)) d[static_cast<std::size_t>(j + 1) * m + i + 1] = kFar;
    }
  }
  std::vector<double> line(static_cast<std::size_t>(m));
  for (int pass = 0; pass < 2; ++pass) {  // columns, then rows
    for (int a = 0; a < m; ++a) {
      for (int b = 0; b < m; ++b)
        line[static_cast<std::size_t>(b)] = d[pass == 0 ? b * m + a : a * m + b];
      const std::vector<double> t = distance_1d(line);
      for (int b = 0; b < m; ++b)
        d[pass == 0 ? b * m + a : a * m + b] = t[static_cast<std::size_t>(b)];
    }
  }
  return d;
}

/// Cells of one 4-connected gap, flood-filled from (i, j), and its deepest cell's distance.
struct Gap {
  int cells = 0;
  double depth_cells = 0.0;
};

Gap flood_gap(const CellGrid& grid, const std::vector<double>& distances, int i, int j,
              std::vector<bool>* seen) {
  const int n = grid.size();
  std::vector<std::pair<int, int>> stack{{i, j}};
  (*seen)[static_cast<std::size_t>(j) * n + i] = true;
  Gap gap;
  while (!stack.empty()) {
    const auto [ci, cj] = stack.back();
    stack.pop_back();
    ++gap.cells;
    gap.depth_cells =
        std::max(gap.depth_cells, distances[static_cast<std::size_t>(cj + 1) * (n + 2) + ci + 1]);
    for (const auto& [di, dj] :
         {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
      const int ni = ci + di;
      const int nj = cj + dj;
      if (ni < 0 || nj < 0 || ni >= n || nj >= n) continue;
      const std::size_t k = static_cast<std::size_t>(nj) * n + ni;
      if ((*seen)[k] || !grid.gap(ni, nj)) continue;
      (*seen)[k] = true;
      stack.emplace_back(ni, nj);
    }
  }
  gap.depth_cells = std::sqrt(gap.depth_cells);
  return gap;
}

CoverageResult summarise(const CellGrid& grid) {
  CoverageResult result;
  const int n = grid.size();
  const std::vector<double> distances = gap_distances(grid);
  std::vector<bool> seen(static_cast<std::size_t>(n) * n, false);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      if (!grid.in_region(i, j)) continue;
      ++result.region_cells;
      if (!grid.gap(i, j) || seen[static_cast<std::size_t>(j) * n + i]) continue;
      const Gap gap = flood_gap(grid, distances, i, j, &seen);
      ++result.gap_count;
      result.uncovered_cells += gap.cells;
      // A gap whose deepest cell is d cells from the covered area is about 2d - 1 cells wide.
      result.largest_gap_um =
          std::max(result.largest_gap_um, (2.0 * gap.depth_cells - 1.0) * grid.cell_um());
      result.largest_gap_area_um2 =
          std::max(result.largest_gap_area_um2, gap.cells * grid.cell_um() * grid.cell_um());
    }
  }
  result.covered_fraction =
      result.region_cells == 0
          ? 0.0
          : 1.0 - static_cast<double>(result.uncovered_cells) / result.region_cells;
  return result;
}

}  // namespace

Status validate(const CoverageOptions& options) {
  if (Status s = detail::check_range("coverage", "fov_um", options.fov_um, 1.0, 5000.0, "um"); !s) {
    return s;
  }
  return detail::check_range("coverage", "cell_um", options.cell_um, 0.5, 100.0, "um");
}

namespace {

/// The region's grid with every view of `positions_m` covered, after the checks both
/// compute_coverage and plan_gap_views make.
Status covered_grid(const std::vector<Eigen::Vector2d>& positions_m, RegionShape shape, double width_mm,
                    const CoverageOptions& options, std::optional<CellGrid>* grid) {
  if (Status s = validate(options); !s) return s;
  if (Status s = detail::check_range("coverage", "width_mm", width_mm, 0.01, 50.0, "mm"); !s)
    return s;
  if (width_mm * kMmToUm / options.cell_um > 20000.0) {
    return Status::error(
        "coverage: width_mm / cell_um gives more than 20000 cells a side; "
        "use a larger cell_um");
  }
  grid->emplace(shape, width_mm * kMmToUm, options.cell_um);
  for (const Eigen::Vector2d& p : positions_m) {
    if (!p.allFinite()) return Status::error("coverage: a position is not finite");
    (*grid)->cover(p.x() * kMToUm, p.y() * kMToUm, options.fov_um / 2.0);
  }
  return Status::ok();
}

/// The gap cell farthest from any non-gap cell, if there is a gap.
std::optional<Eigen::Vector2d> widest_gap_centre_um(const CellGrid& grid) {
  const std::vector<double> distances = gap_distances(grid);
  const int n = grid.size();
  double best = 0.0;
  std::optional<Eigen::Vector2d> centre;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double d = distances[static_cast<std::size_t>(j + 1) * (n + 2) + i + 1];
      if (!grid.gap(i, j) || d <= best) continue;
      best = d;
      centre = grid.centre_um(i, j);
    }
  }
  return centre;
}

}  // namespace

Status compute_coverage(const std::vector<Eigen::Vector2d>& positions_m, RegionShape shape,
                        double width_mm, const CoverageOptions& options, CoverageResult* out) {
  if (out == nullptr) return Status::error("coverage: no output given (out is null)");
  std::optional<CellGrid> grid;
  if (Status s = covered_grid(positions_m, shape, width_mm, options, &grid); !s) return s;
  *out = summarise(*grid);
  return Status::ok();
}

Status plan_gap_views(const std::vector<Eigen::Vector2d>& positions_m, RegionShape shape, double width_mm,
                      const CoverageOptions& options, double view_radius_um, int max_views,
                      std::vector<Eigen::Vector2d>* views_m) {
  if (views_m == nullptr) return Status::error("coverage: no output given (views_m is null)");
  if (!(view_radius_um > 0.0 && view_radius_um <= options.fov_um / 2.0)) {
    return Status::error("coverage: view_radius_um must be in (0, fov_um / 2]");
  }
  if (max_views < 1) return Status::error("coverage: max_views must be at least 1");
  std::optional<CellGrid> grid;
  if (Status s = covered_grid(positions_m, shape, width_mm, options, &grid); !s) return s;
  views_m->clear();
  while (static_cast<int>(views_m->size()) < max_views) {
    const std::optional<Eigen::Vector2d> centre_um = widest_gap_centre_um(*grid);
    if (!centre_um) break;
    grid->cover(centre_um->x(), centre_um->y(), view_radius_um);
    views_m->push_back(*centre_um / kMToUm);
  }
  return Status::ok();
}

std::vector<Eigen::Vector2d> nearest_first(const Eigen::Vector2d& start, std::vector<Eigen::Vector2d> points) {
  std::vector<Eigen::Vector2d> path;
  Eigen::Vector2d here = start;
  while (!points.empty()) {
    const auto nearest = std::min_element(points.begin(), points.end(), [&here](const auto& a, const auto& b) {
      return (a - here).squaredNorm() < (b - here).squaredNorm();
    });
    here = *nearest;
    path.push_back(here);
    points.erase(nearest);
  }
  return path;
}

Status compute_coverage(const std::vector<Waypoint>& local, const LocalTrajectoryOptions& plan,
                        const CoverageOptions& options, CoverageResult* out) {
  const RegionShape shape =
      plan.pattern == Pattern::kRaster ? RegionShape::kSquare : RegionShape::kDisc;
  return compute_coverage(plane_positions(local), shape, plan.width_mm, options, out);
}

}  // namespace endoscan::scan
