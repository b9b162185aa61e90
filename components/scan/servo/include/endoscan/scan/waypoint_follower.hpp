#pragma once
/// @file waypoint_follower.hpp
/// The desired probe pose at time t along a planned trajectory, at a given speed.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace endoscan::scan {

/// How fast the desired pose moves along the path.
struct WaypointFollowerOptions {
  /// Translation speed of the tip along the path, mm/s (default 1, the paper's scanning
  /// speed range; range 0.01-50).
  double speed_mm_s = 1.0;
  /// Largest rotation rate, deg/s (default 10, range 0.1-180). A segment takes the longer of
  /// its translation at speed_mm_s and its rotation at this rate, so a turn on the spot does
  /// not happen in zero time.
  double angular_speed_deg_s = 10.0;
};

/// Ok, or an error naming the field, its value and the allowed range.
core::Status validate(const WaypointFollowerOptions& options);

/// The desired pose at one time and where it is on the path.
struct FollowerSample {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< T_C^D* at t
  int segment = 0;          ///< from waypoint `segment` to `segment + 1` (N-1 when finished)
  int waypoint_index = 0;   ///< the waypoint being tracked (heading to), from 0, < count
  int waypoint_count = 0;   ///< N, the path's waypoints
  double progress_fraction = 0.0;  ///< t over the path's duration, 0..1
  bool finished = false;           ///< t at or past the last waypoint's arrival
};

/// Turns waypoints T_C^D* (camera frame, metres) into the desired pose at time t since the
/// start: between the two waypoints bracketing t, the translation is lerped and the rotation
/// slerped with one fraction, so the tip moves at speed_mm_s (slower where the angular limit
/// governs) and arrives at every waypoint exactly. Past the end it holds the last waypoint.
/// Duplicate consecutive waypoints take no time. Not thread-safe; no exceptions.
class WaypointFollower {
 public:
  /// Validates options and path (at least one waypoint, every pose finite and rigid) and
  /// computes the arrival times. On error nothing changes.
  core::Status set_path(const std::vector<Eigen::Isometry3d>& poses,
                        const WaypointFollowerOptions& options);
  /// The desired pose at t_s seconds since the start (finite, >= 0). Error without a path.
  core::Status sample(double t_s, FollowerSample* out) const;

  bool has_path() const { return !poses_.empty(); }
  int waypoint_count() const { return static_cast<int>(poses_.size()); }
  /// When the last waypoint is reached, s.
  double duration_s() const { return arrival_s_.empty() ? 0.0 : arrival_s_.back(); }
  /// When waypoint i is reached, s.
  double arrival_s(int i) const { return arrival_s_.at(static_cast<std::size_t>(i)); }
  const WaypointFollowerOptions& options() const { return options_; }

 private:
  double segment_duration_s(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) const;

  WaypointFollowerOptions options_;
  std::vector<Eigen::Isometry3d> poses_;
  std::vector<double> arrival_s_;  ///< cumulative, arrival_s_[0] = 0
};

}  // namespace endoscan::scan
