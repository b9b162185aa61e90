#pragma once
/// @file kalman_pose_filter.hpp
/// The probe pose filter: the paper's constant-velocity Kalman filter over the camera pose
/// and the pCLE mosaic position, applied in timestamp order.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/pose_filter_options.hpp"
#include "endoscan/scan/pose_measurements.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace endoscan::scan {

namespace model {
struct FilterState;
}

/// Fuses T_C^D from the camera (25 Hz, 6 DoF) with the probe tip's in-plane position from the
/// mosaic (80 Hz, 2 DoF along T_C^I's x and y axes) in the paper's 12-state model (position,
/// velocity, roll-pitch-yaw, their rates; A from the interval between stamps), optionally with
/// two states for the mosaic's offset. Initialised by the first camera measurement; camera
/// only whenever pCLE measurements are absent or invalid. Measurements are kept, in stamp
/// order, with the state after each, for window_s: one older than the newest is inserted in
/// order and the filter re-run from there, so arrival order does not change the result; one
/// older than the window is rejected and counted. estimate_at() predicts without changing
/// the filter, for publishing between measurements. Not thread-safe; no exceptions.
class KalmanPoseFilter {
 public:
  KalmanPoseFilter();
  ~KalmanPoseFilter();
  KalmanPoseFilter(const KalmanPoseFilter& other);
  KalmanPoseFilter& operator=(const KalmanPoseFilter& other);
  KalmanPoseFilter(KalmanPoseFilter&&) noexcept;
  KalmanPoseFilter& operator=(KalmanPoseFilter&&) noexcept;

  /// Validates and takes the options; resets the filter. On error nothing changes.
  core::Status configure(const PoseFilterOptions& options);
  /// Forgets all measurements and the state; keeps options and regions.
  void reset();

  /// T_C^I of a region (mosaic frame to camera frame); replaces an earlier one of that id.
  core::Status set_region(const std::string& region_id, const Eigen::Isometry3d& T_camera_mosaic);

  /// Error (and counted) for NaN values, a bad quaternion or covariance, or a stamp older
  /// than the window; ok otherwise, including when applied late.
  core::Status add_camera(const CameraPoseMeasurement& m);
  /// Likewise; also an error for an unknown region. valid == false: ignored, ok, counted.
  core::Status add_pcle(const PcleShiftMeasurement& m);

  /// The estimate at stamp_ns, predicted from the last state at or before it. Error when not
  /// initialised, older than the history, or more than max_prediction_s past the newest
  /// measurement.
  core::Status estimate_at(std::int64_t stamp_ns, PoseEstimate* out) const;

  bool initialized() const;
  /// Stamp of the newest measurement accepted (0 before any).
  std::int64_t newest_stamp_ns() const { return newest_stamp_ns_; }
  const PoseFilterCounters& counters() const { return counters_; }
  /// pCLE positions past the gate since the filter started (mosaic jumps the offset took up).
  std::uint64_t pcle_jumps() const;
  const PoseFilterOptions& options() const { return options_; }

 private:
  enum class Sensor { kCamera = 0, kPcle = 1 };
  struct Entry;
  struct Region {
    std::string id;
    Eigen::Isometry3d T_camera_mosaic;
  };

  core::Status insert(Entry entry);
  std::size_t restart_index(std::size_t inserted) const;
  void replay(std::size_t from);
  bool pairable(std::size_t i, const model::FilterState& state) const;
  void apply_single(const Entry& entry, model::FilterState& state) const;
  void apply_pair(const Entry& first, const Entry& second, model::FilterState& state) const;
  void prune();
  const model::FilterState& state_before(std::size_t index) const;

  PoseFilterOptions options_;
  std::vector<Region> regions_;
  std::vector<Entry> history_;  ///< sorted by (stamp, sensor, arrival); ~50 entries
  std::unique_ptr<model::FilterState> base_;  ///< the state before history_.front()
  std::int64_t newest_stamp_ns_ = 0;
  bool any_accepted_ = false;
  std::uint64_t arrivals_ = 0;
  PoseFilterCounters counters_;
};

}  // namespace endoscan::scan
