#pragma once
/// @file marker_tracker_component.hpp
/// The `marker_tracker` component.

#include "endoscan/core/component.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/marker/marker.hpp"
#include "endoscan/marker/marker_tracker.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace endoscan::marker {

/// The probe's pose from the laparoscope: every left image goes through MarkerTracker (blobs,
/// identification, Lucas-Kanade, EPnP, optionally the right image's dots), and a trusted pose is
/// published as /probe/marker_pose (T_C^M), /probe/camera_pose (T_C^D = T_C^M * T_M^D, the
/// measured probe tip, when a probe-tip calibration is loaded) and
/// /probe/camera_pose_with_covariance (T_C^D with its 6x6 covariance, what a Kalman filter
/// wants). Every image also yields an endoscan_msgs/MarkerStatus on /probe/marker_status saying
/// whether a pose was published and, if not, why: an untrusted pose is never published. The
/// camera model comes from `calibration_file` or the latched camera_info topics, as
/// stereo_image_proc does. Images are subscribed to lazily, only while someone listens to an
/// output, because 25 Hz bgr8 pairs cost bandwidth.
class MarkerTrackerComponent : public core::Component {
 public:
  MarkerTrackerComponent(core::Node& node, const core::Params& params);
  ~MarkerTrackerComponent() override;
  MarkerTrackerComponent(const MarkerTrackerComponent&) = delete;
  MarkerTrackerComponent& operator=(const MarkerTrackerComponent&) = delete;

 private:
  struct Pending;
  void declare_options(const core::Params& params);
  void load_probe_tip(const core::Params& params);
  void create_outputs();
  void on_camera_info(const sensor_msgs::msg::CameraInfo& msg, bool left);
  void on_image(const sensor_msgs::msg::Image& msg, bool left);
  void process(const cv::Mat& left, const cv::Mat& right, std::int64_t stamp_ns);
  core::Status ensure_tracker();
  void report_bad_image(const std::string& why, std::int64_t stamp_ns);
  void publish_pose(const MarkerObservation& observation, std::int64_t stamp_ns);
  void publish_status(const MarkerObservation& observation, std::int64_t stamp_ns, double processing_ms);
  void log_state_change(const MarkerObservation& observation);
  void update_subscriptions();
  bool has_listeners() const;

  core::Node& node_;
  Marker marker_;
  TrackerOptions options_;
  std::string calibration_file_;
  std::string frame_id_;
  std::optional<Eigen::Isometry3d> T_marker_tip_;
  std::optional<stereo::StereoCalibration> calibration_;
  std::optional<stereo::CameraCalibration> left_info_, right_info_;
  MarkerTracker tracker_;
  bool tracker_ready_ = false;
  std::unique_ptr<Pending> pending_;
  TrackStatus last_status_ = TrackStatus::kNotInitialised;
  bool right_missing_logged_ = false;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseStamped>> marker_pub_, camera_pub_;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseWithCovarianceStamped>> camera_cov_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::MarkerStatus>> status_pub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::CameraInfo>> left_info_sub_, right_info_sub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::Image>> left_sub_, right_sub_;
  std::shared_ptr<core::Timer> lazy_timer_;
};

/// The right camera's pose relative to the left (x_right = R * x_left + T) from two
/// camera_info messages of a rectified pair: R_right_left = R_r^T R_l and T = R_r^T * b, where
/// b = (P_r(0,3) / P_r(0,0), P_r(1,3) / P_r(1,1), 0) is the baseline in the rectified frame.
stereo::StereoCalibration stereo_from_camera_infos(const stereo::CameraCalibration& left,
                                                   const stereo::CameraCalibration& right);

}  // namespace endoscan::marker
