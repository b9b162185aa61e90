#include "endoscan/scan/global_trajectory.hpp"

#include "option_checks.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace endoscan::scan {
namespace {

using core::Status;

constexpr double kMmToM = 1e-3;

/// Steps for one segment: whichever of the translation and rotation limits needs more.
int segment_steps(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to,
                  const GlobalTrajectoryOptions& options) {
  const double distance_mm = (to.translation() - from.translation()).norm() / kMmToM;
  const double angle_deg = detail::rotation_angle_deg(from.linear().transpose() * to.linear());
  const double steps = std::max(std::ceil(distance_mm / options.step_mm - 1e-9),
                                std::ceil(angle_deg / options.step_deg - 1e-9));
  return std::max(1, static_cast<int>(steps));
}

/// Appends the segment's poses after `from` (lerp of translation, slerp of rotation).
void append_segment(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to, Pattern pattern,
                    const GlobalTrajectoryOptions& options, std::vector<Waypoint>* out) {
  const Eigen::Quaterniond q_from(from.linear());
  const Eigen::Quaterniond q_to(to.linear());
  const int steps = segment_steps(from, to, options);
  for (int i = 1; i <= steps; ++i) {
    const double s = static_cast<double>(i) / steps;
    Waypoint w;
    if (i == steps) {
      w.pose = to;  // exactly, not up to the slerp's rounding
    } else {
      w.pose.linear() = q_from.slerp(s, q_to).normalized().toRotationMatrix();
      w.pose.translation() = (1.0 - s) * from.translation() + s * to.translation();
    }
    w.pattern = pattern;
    w.index = static_cast<int>(out->size());
    w.arc_length_m =
        out->back().arc_length_m + (w.pose.translation() - out->back().pose.translation()).norm();
    out->push_back(w);
  }
}

Status check_pose(const char* name, const Eigen::Isometry3d& pose) {
  if (std::string p = detail::rigid_pose_problem(pose); !p.empty()) {
    return Status::error(std::string("global trajectory: the ") + name + " pose " + p);
  }
  return Status::ok();
}

}  // namespace

Status validate(const GlobalTrajectoryOptions& options) {
  const char* owner = "global trajectory";
  if (Status s = detail::check_range(owner, "step_mm", options.step_mm, 0.01, 50.0, "mm"); !s) {
    return s;
  }
  if (Status s = detail::check_range(owner, "step_deg", options.step_deg, 0.01, 45.0, "deg"); !s) {
    return s;
  }
  return detail::check_range(owner, "hover_mm", options.hover_mm, 0.0, 100.0, "mm");
}

Eigen::Isometry3d approach_pose(const Eigen::Isometry3d& T_camera_start, double hover_mm) {
  Eigen::Isometry3d T = T_camera_start;
  T.translation() -= hover_mm * kMmToM * T_camera_start.linear().col(2);
  return T;
}

Status plan_global_trajectory(const Eigen::Isometry3d& T_camera_standby,
                              const Eigen::Isometry3d& T_camera_start,
                              const GlobalTrajectoryOptions& options, std::vector<Waypoint>* out) {
  if (out == nullptr) return Status::error("global trajectory: no output given (out is null)");
  if (Status s = validate(options); !s) return s;
  if (Status s = check_pose("standby", T_camera_standby); !s) return s;
  if (Status s = check_pose("start", T_camera_start); !s) return s;
  std::vector<Waypoint> waypoints(1);
  waypoints.front().pose = T_camera_standby;
  if (options.hover_mm > 0.0) {
    const Eigen::Isometry3d approach = approach_pose(T_camera_start, options.hover_mm);
    append_segment(T_camera_standby, approach, Pattern::kTransfer, options, &waypoints);
    append_segment(approach, T_camera_start, Pattern::kApproach, options, &waypoints);
  } else {
    append_segment(T_camera_standby, T_camera_start, Pattern::kTransfer, options, &waypoints);
  }
  *out = std::move(waypoints);
  return Status::ok();
}

}  // namespace endoscan::scan
