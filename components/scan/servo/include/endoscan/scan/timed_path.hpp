#pragma once
/// @file timed_path.hpp
/// A path whose every pose carries the time the tip should be there: what the scan executive
/// sends the visual servo on /servo/path, and what the servo samples at each control step.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace endoscan::scan {

/// The desired pose at one time and where it is on the path.
struct TimedSample {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< T_C^D* at the time asked
  int waypoint_index = 0;  ///< the waypoint being headed to (0 before the start), < count
  int waypoint_count = 0;
  double progress_fraction = 0.0;  ///< time since the first pose over the path's duration, 0..1
  bool finished = false;           ///< at or past the last pose's time
};

/// Poses T_C^D* with absolute times (ns, the node clock). Before the first time it gives the
/// first pose, after the last the last one; in between the translation is lerped and the
/// rotation slerped between the two poses bracketing the time, so a path timed by
/// WaypointFollower's arrival times is followed at its speed. A single pose is a hold.
/// Not thread-safe; no exceptions.
class TimedPath {
 public:
  /// Checks that there are as many stamps as poses, at least one, stamps non-decreasing and
  /// every pose finite and rigid. On error nothing changes.
  core::Status set(const std::vector<std::int64_t>& stamps_ns, const std::vector<Eigen::Isometry3d>& poses);
  void clear();

  /// Stamps start_ns + arrival_s[i] for a path timed by a follower (arrival_s from 0).
  static std::vector<std::int64_t> stamps_from_arrivals(std::int64_t start_ns, const std::vector<double>& arrival_s);

  /// The desired pose at now_ns. Precondition: !empty().
  TimedSample sample(std::int64_t now_ns) const;

  bool empty() const { return poses_.empty(); }
  int size() const { return static_cast<int>(poses_.size()); }
  std::int64_t start_ns() const { return stamps_ns_.empty() ? 0 : stamps_ns_.front(); }
  std::int64_t end_ns() const { return stamps_ns_.empty() ? 0 : stamps_ns_.back(); }
  const std::vector<Eigen::Isometry3d>& poses() const { return poses_; }
  const std::vector<std::int64_t>& stamps_ns() const { return stamps_ns_; }

 private:
  std::vector<std::int64_t> stamps_ns_;
  std::vector<Eigen::Isometry3d> poses_;
};

}  // namespace endoscan::scan
