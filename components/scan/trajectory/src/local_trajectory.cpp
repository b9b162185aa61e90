#include "endoscan/scan/local_trajectory.hpp"

#include "option_checks.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace endoscan::scan {
namespace {

using core::Status;

constexpr double kMmToM = 1e-3;
constexpr double kUmToM = 1e-6;
/// Guards against a Δl so small for w that the plan would not fit in memory.
constexpr double kMaxWaypoints = 2e6;
/// Tolerance of the region test, so points exactly on the border count as inside.
constexpr double kBorderM = 1e-12;

/// A point of a pattern on the tangent plane, before it is posed.
struct PlanePoint {
  Eigen::Vector2d xy_m;
  int row = -1;
  bool in_region = false;
};

std::vector<PlanePoint> spiral_points(const LocalTrajectoryOptions& options) {
  const SpiralParameters p = spiral_parameters(options);
  const double step_m = options.step_um * kUmToM;
  std::vector<PlanePoint> points(static_cast<std::size_t>(p.last_index) + 1);
  for (int k = 0; k <= p.last_index; ++k) {
    const double theta = std::sqrt(2.0 * k * step_m / p.b_m);
    const double r_m = p.b_m * theta;
    PlanePoint& point = points[static_cast<std::size_t>(k)];
    point.xy_m = r_m * Eigen::Vector2d(std::cos(theta), std::sin(theta));
    point.in_region = r_m <= options.width_mm * kMmToM / 2.0 + kBorderM;
  }
  return points;
}

int raster_rows(const LocalTrajectoryOptions& options) {
  return static_cast<int>(std::floor(options.width_mm * 1e3 / options.line_spacing_um + 1e-9)) + 1;
}

/// Points per row: symmetric about the centre, Δl apart, reaching at least overshoot beyond
/// the region on both ends.
int raster_row_steps(const LocalTrajectoryOptions& options) {
  const double length_m = (options.width_mm + 2.0 * options.overshoot_mm) * kMmToM;
  return static_cast<int>(std::ceil(length_m / (options.step_um * kUmToM) - 1e-9));
}

/// The half circle of diameter Δf from the end of one row to the start of the next, beyond
/// the row's end (outside the region), points at most Δl apart along the arc.
void append_turn(double x_end_m, double y_from_m, double dy_m, double step_m,
                 std::vector<PlanePoint>* points) {
  const double r_m = dy_m / 2.0;
  const int steps = std::max(2, static_cast<int>(std::ceil(detail::kPi * r_m / step_m - 1e-9)));
  const double side = x_end_m > 0.0 ? 1.0 : -1.0;
  for (int k = 1; k < steps; ++k) {
    const double phi = -detail::kPi / 2.0 + detail::kPi * k / steps;
    PlanePoint point;
    point.xy_m = {x_end_m + side * r_m * std::cos(phi), y_from_m + r_m + r_m * std::sin(phi)};
    points->push_back(point);
  }
}

/// From the start position (the region's centre, where the global trajectory ends) straight
/// to the first row's first point, Δl apart, so no step of the plan is longer than Δl.
void append_lead_in(const Eigen::Vector2d& first_m, const LocalTrajectoryOptions& options,
                    std::vector<PlanePoint>* points) {
  const double half_w_m = options.width_mm * kMmToM / 2.0;
  const int steps = static_cast<int>(std::ceil(first_m.norm() / (options.step_um * kUmToM) - 1e-9));
  for (int k = 0; k < steps; ++k) {
    PlanePoint point;
    point.xy_m = first_m * (static_cast<double>(k) / steps);
    point.in_region = point.xy_m.cwiseAbs().maxCoeff() <= half_w_m + kBorderM;
    points->push_back(point);
  }
}

std::vector<PlanePoint> raster_points(const LocalTrajectoryOptions& options) {
  const int rows = raster_rows(options);
  const int steps = raster_row_steps(options);
  const double step_m = options.step_um * kUmToM;
  const double dy_m = options.line_spacing_um * kUmToM;
  const double half_w_m = options.width_mm * kMmToM / 2.0;
  const double x0_m = -steps * step_m / 2.0;
  const double y0_m = -(rows - 1) * dy_m / 2.0;
  std::vector<PlanePoint> points;
  append_lead_in(Eigen::Vector2d(x0_m, y0_m), options, &points);
  for (int row = 0; row < rows; ++row) {
    const double direction = row % 2 == 0 ? 1.0 : -1.0;
    for (int i = 0; i <= steps; ++i) {
      PlanePoint point;
      point.xy_m = {direction * (x0_m + i * step_m), y0_m + row * dy_m};
      point.row = row;
      point.in_region = std::abs(point.xy_m.x()) <= half_w_m + kBorderM &&
                        std::abs(point.xy_m.y()) <= half_w_m + kBorderM;
      points.push_back(point);
    }
    if (row + 1 < rows)
      append_turn(-direction * x0_m, points.back().xy_m.y(), dy_m, step_m, &points);
  }
  return points;
}

double planned_waypoints(const LocalTrajectoryOptions& options) {
  if (options.pattern == Pattern::kSpiral) {
    return spiral_parameters(options).length_m / (options.step_um * kUmToM) + 1.0;
  }
  const double turn = detail::kPi * options.line_spacing_um / 2.0 / options.step_um + 2.0;
  const double lead_in = 2.0 * options.width_mm * 1e3 / options.step_um;
  return raster_rows(options) * (raster_row_steps(options) + 1.0 + turn) + lead_in;
}

std::vector<Waypoint> pose_points(const Eigen::Isometry3d& T_camera_start, Pattern pattern,
                                  const std::vector<PlanePoint>& points) {
  std::vector<Waypoint> waypoints(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    Waypoint& w = waypoints[i];
    w.pose = T_camera_start * Eigen::Translation3d(points[i].xy_m.x(), points[i].xy_m.y(), 0.0);
    w.pattern = pattern;
    w.index = static_cast<int>(i);
    w.row = points[i].row;
    w.in_region = points[i].in_region;
    w.plane_xy_m = points[i].xy_m;
    if (i > 0)
      w.arc_length_m = waypoints[i - 1].arc_length_m + (points[i].xy_m - points[i - 1].xy_m).norm();
  }
  return waypoints;
}

}  // namespace

Status validate(const LocalTrajectoryOptions& options) {
  const char* owner = "local trajectory";
  if (options.pattern != Pattern::kSpiral && options.pattern != Pattern::kRaster) {
    return Status::error(std::string(owner) + ": pattern = " + to_string(options.pattern) +
                         " is not a local pattern; use spiral or raster");
  }
  if (Status s = detail::check_range(owner, "width_mm", options.width_mm, 0.2, 5.0, "mm"); !s) {
    return s;
  }
  if (Status s = detail::check_range(owner, "line_spacing_um", options.line_spacing_um, 1.0,
                                     std::min(2000.0, options.width_mm * 1e3), "um");
      !s) {
    return s;
  }
  if (Status s = detail::check_range(owner, "step_um", options.step_um, 0.5, 500.0, "um"); !s) {
    return s;
  }
  if (Status s = detail::check_range(owner, "overshoot_mm", options.overshoot_mm, 0.0, 2.0, "mm");
      !s) {
    return s;
  }
  if (planned_waypoints(options) > kMaxWaypoints) {
    return Status::error(std::string(owner) + ": step_um = " + detail::fixed(options.step_um) +
                         " gives more than 2e6 waypoints over width_mm = " +
                         detail::fixed(options.width_mm) + "; use a larger step");
  }
  return Status::ok();
}

SpiralParameters spiral_parameters(const LocalTrajectoryOptions& options) {
  SpiralParameters p;
  const double w_m = options.width_mm * kMmToM;
  p.b_m = options.line_spacing_um * kUmToM / (2.0 * detail::kPi);
  p.length_m = p.b_m / 2.0 * std::pow(w_m / (2.0 * p.b_m), 2.0);
  const double last = std::floor(p.length_m / (options.step_um * kUmToM) + 1e-9);
  p.last_index = static_cast<int>(std::min(last, kMaxWaypoints));  // validate() rejects more
  return p;
}

Status plan_local_trajectory(const Eigen::Isometry3d& T_camera_start,
                             const LocalTrajectoryOptions& options, std::vector<Waypoint>* out) {
  if (out == nullptr) return Status::error("local trajectory: no output given (out is null)");
  if (Status s = validate(options); !s) return s;
  if (std::string p = detail::rigid_pose_problem(T_camera_start); !p.empty()) {
    return Status::error("local trajectory: the start pose " + p);
  }
  const std::vector<PlanePoint> points =
      options.pattern == Pattern::kSpiral ? spiral_points(options) : raster_points(options);
  *out = pose_points(T_camera_start, options.pattern, points);
  return Status::ok();
}

}  // namespace endoscan::scan
