#pragma once
/// @file pose_filter_component.hpp
/// The `pose_filter` component: /probe/camera_pose_with_covariance + /mosaic/shift +
/// /mosaic/info -> /probe/pose (the filtered T_C^D with covariance).

#include "endoscan/core/component.hpp"
#include "endoscan/scan/kalman_pose_filter.hpp"

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

namespace endoscan::scan {

/// A thin DDS shell around KalmanPoseFilter. Each camera pose (with its covariance; an
/// all-zero covariance means "unknown" and takes the options' sd) and each valid MosaicShift
/// goes into the filter by its stamp, so late ones are replayed in order; /mosaic/info with
/// origin_pose_known gives the filter the region's T_C^I, and shifts of a region whose T_C^I
/// is not known yet are counted and dropped (the mosaicker takes the origin at the region's
/// first frame, so a few always come first). A timer at rate_hz publishes /probe/pose =
/// estimate_at(now), stamped now, frame camera, only once the filter is initialised and
/// while the newest camera stamp is younger than stale_after_s: the in-plane pCLE position
/// alone must not keep a pose alive whose depth and orientation nobody measures. On going
/// stale it stops and warns once (the servo's watchdog then holds the robot); the next fresh
/// camera pose resumes it, and one more than max_prediction_s after the previous camera pose
/// restarts the filter from that pose (the old velocity says nothing about the new motion).
/// A summary line every stats_period_s gives the period's counters.
class PoseFilterComponent : public core::Component {
 public:
  PoseFilterComponent(core::Node& node, const core::Params& params);
  ~PoseFilterComponent() override;
  PoseFilterComponent(const PoseFilterComponent&) = delete;
  PoseFilterComponent& operator=(const PoseFilterComponent&) = delete;

  /// The filter's counters since start, across restarts. Call only while the node is
  /// stopped (the executor thread writes them).
  PoseFilterCounters counters() const;

 private:
  /// Counts the filter does not keep, since the last summary line.
  struct PeriodStats {
    std::uint64_t published = 0;
    std::uint64_t no_origin = 0;  ///< shifts dropped: their region's T_C^I unknown
    std::uint64_t estimate_failed = 0;
  };

  static PoseFilterOptions declare_filter_options(const core::Params& params);
  static void declare_offset_and_timing(const core::Params& params, PoseFilterOptions* o);
  void declare_component_options(const core::Params& params);
  void on_camera_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg);
  void on_shift(const endoscan_msgs::msg::MosaicShift& msg);
  void on_info(const endoscan_msgs::msg::MosaicInfo& msg);
  void restart_filter(std::int64_t gap_ns);
  void note_rejected(const char* topic, const core::Status& status);
  void publish_pose();
  bool fresh(std::int64_t now_ns);
  void log_summary();

  core::Node& node_;
  KalmanPoseFilter filter_;
  double rate_hz_ = 100.0;
  double stale_after_s_ = 0.25;
  double stats_period_s_ = 10.0;
  std::int64_t newest_camera_ns_ = -1;   ///< newest camera stamp given to the filter; -1: none
  bool publishing_ = false;              ///< false after going stale, until fresh input
  bool stale_warned_ = false;
  bool rejected_warned_ = false;         ///< the first rejection warns, later ones are summed up
  std::string last_rejection_;
  std::map<std::string, Eigen::Isometry3d> regions_;  ///< T_C^I by region id, as given
  std::map<std::string, std::uint64_t> dropped_by_region_;  ///< shifts before T_C^I, per region
  /// Counts the current filter does not hold: earlier filters' (before a restart) and
  /// messages that never reached it (unreadable poses).
  PoseFilterCounters outside_filter_;
  PoseFilterCounters last_summary_counters_;
  PeriodStats period_;
  std::chrono::steady_clock::time_point last_summary_;
  geometry_msgs::msg::PoseWithCovarianceStamped pose_msg_;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseWithCovarianceStamped>> pose_pub_;
  std::shared_ptr<core::Subscription<geometry_msgs::msg::PoseWithCovarianceStamped>> camera_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::MosaicShift>> shift_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::MosaicInfo>> info_sub_;
  std::shared_ptr<core::Timer> publish_timer_, stats_timer_;
};

/// The camera measurement a message holds: stamp, T_C^D and, unless all 36 entries are 0,
/// its covariance (ROS order, row-major). Fails on a bad pose (NaN, not a unit quaternion).
core::Status camera_measurement_from_msg(const geometry_msgs::msg::PoseWithCovarianceStamped& msg,
                                         CameraPoseMeasurement* out);

}  // namespace endoscan::scan
