#include "endoscan/scan/timed_path.hpp"

#include "endoscan/scan/checks.hpp"
#include "endoscan/scan/pose_interpolation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace endoscan::scan {

core::Status TimedPath::set(const std::vector<std::int64_t>& stamps_ns, const std::vector<Eigen::Isometry3d>& poses) {
  if (poses.empty()) return core::Status::error("timed path: no poses");
  if (stamps_ns.size() != poses.size()) {
    return core::Status::error("timed path: " + std::to_string(stamps_ns.size()) + " stamps for " +
                               std::to_string(poses.size()) + " poses");
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (i > 0 && stamps_ns[i] < stamps_ns[i - 1]) {
      return core::Status::error("timed path: pose " + std::to_string(i) + " is stamped before pose " +
                                 std::to_string(i - 1) + "; stamps must not decrease");
    }
    if (const std::string problem = detail::rigid_pose_problem(poses[i]); !problem.empty()) {
      return core::Status::error("timed path: pose " + std::to_string(i) + ": " + problem);
    }
  }
  stamps_ns_ = stamps_ns;
  poses_ = poses;
  return core::Status::ok();
}

void TimedPath::clear() {
  stamps_ns_.clear();
  poses_.clear();
}

std::vector<std::int64_t> TimedPath::stamps_from_arrivals(std::int64_t start_ns, const std::vector<double>& arrival_s) {
  std::vector<std::int64_t> stamps;
  stamps.reserve(arrival_s.size());
  for (const double t : arrival_s) stamps.push_back(start_ns + static_cast<std::int64_t>(std::llround(t * 1e9)));
  return stamps;
}

TimedSample TimedPath::sample(std::int64_t now_ns) const {
  TimedSample out;
  out.waypoint_count = size();
  const std::int64_t duration_ns = end_ns() - start_ns();
  out.progress_fraction =
      duration_ns > 0 ? std::clamp(static_cast<double>(now_ns - start_ns()) / static_cast<double>(duration_ns), 0.0, 1.0)
                      : (now_ns >= end_ns() ? 1.0 : 0.0);
  if (now_ns >= end_ns()) {
    out.pose = poses_.back();
    out.waypoint_index = size() - 1;
    out.finished = true;
    return out;
  }
  // The first pose stamped after now is the one being headed to.
  const auto next = std::upper_bound(stamps_ns_.begin(), stamps_ns_.end(), now_ns);
  const auto to = static_cast<std::size_t>(next - stamps_ns_.begin());
  out.waypoint_index = static_cast<int>(to);
  if (to == 0) {
    out.pose = poses_.front();
    return out;
  }
  const double span_ns = static_cast<double>(stamps_ns_[to] - stamps_ns_[to - 1]);
  const double s = static_cast<double>(now_ns - stamps_ns_[to - 1]) / span_ns;
  out.pose = interpolate_pose(poses_[to - 1], poses_[to], s);
  return out;
}

}  // namespace endoscan::scan
