#include "endoscan/scan/waypoint_follower.hpp"

#include "endoscan/scan/pose_interpolation.hpp"
#include "servo_checks.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace endoscan::scan {
namespace {

using core::Status;
constexpr const char* kOwner = "waypoint follower";

}  // namespace

Status validate(const WaypointFollowerOptions& options) {
  using servo_detail::check_range;
  if (Status s = check_range(kOwner, "speed_mm_s", options.speed_mm_s, 0.01, 50.0, "mm/s"); !s) {
    return s;
  }
  return check_range(kOwner, "angular_speed_deg_s", options.angular_speed_deg_s, 0.1, 180.0,
                     "deg/s");
}

Status WaypointFollower::set_path(const std::vector<Eigen::Isometry3d>& poses,
                                  const WaypointFollowerOptions& options) {
  if (Status s = validate(options); !s) return s;
  if (poses.empty()) return Status::error("waypoint follower: the path has no waypoints");
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const std::string name = "waypoint " + std::to_string(i);
    if (Status s = servo_detail::check_rigid(kOwner, name.c_str(), poses[i]); !s) return s;
  }
  options_ = options;
  poses_ = poses;
  arrival_s_.assign(1, 0.0);
  for (std::size_t i = 1; i < poses_.size(); ++i) {
    arrival_s_.push_back(arrival_s_.back() + segment_duration_s(poses_[i - 1], poses_[i]));
  }
  return Status::ok();
}

double WaypointFollower::segment_duration_s(const Eigen::Isometry3d& from,
                                            const Eigen::Isometry3d& to) const {
  const double distance_mm = (to.translation() - from.translation()).norm() / servo_detail::kMmToM;
  const double angle_deg =
      servo_detail::rotation_angle_deg(from.linear().transpose() * to.linear());
  return std::max(distance_mm / options_.speed_mm_s, angle_deg / options_.angular_speed_deg_s);
}

Status WaypointFollower::sample(double t_s, FollowerSample* out) const {
  if (out == nullptr) return Status::error("waypoint follower: no output given (out is null)");
  if (poses_.empty()) return Status::error("waypoint follower: no path (call set_path() first)");
  if (!std::isfinite(t_s) || t_s < 0.0) {
    return Status::error("waypoint follower: t_s = " + servo_detail::fixed(t_s, 3) +
                         " is not a time since the start (finite, >= 0)");
  }
  const int count = waypoint_count();
  FollowerSample sample;
  sample.waypoint_count = count;
  const double duration = duration_s();
  if (t_s >= duration) {
    sample.pose = poses_.back();
    sample.segment = count - 1;
    sample.waypoint_index = count - 1;
    sample.progress_fraction = 1.0;
    sample.finished = true;
    *out = sample;
    return Status::ok();
  }
  // The first waypoint arriving after t closes the bracket; t < duration, so there is one, and
  // zero-length segments (equal arrival times) are skipped.
  const auto upper = std::upper_bound(arrival_s_.begin(), arrival_s_.end(), t_s);
  const int next = static_cast<int>(upper - arrival_s_.begin());
  const double t0 = arrival_s_[static_cast<std::size_t>(next - 1)];
  const double s = (t_s - t0) / (*upper - t0);
  sample.pose = interpolate_pose(poses_[static_cast<std::size_t>(next - 1)],
                                 poses_[static_cast<std::size_t>(next)], s);
  sample.segment = next - 1;
  sample.waypoint_index = next;
  sample.progress_fraction = t_s / duration;
  *out = sample;
  return Status::ok();
}

}  // namespace endoscan::scan
