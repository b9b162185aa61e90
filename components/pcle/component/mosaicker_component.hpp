#pragma once
/// @file mosaicker_component.hpp
/// The `mosaicker` component: /pcle/image -> /mosaic/shift, /mosaic/image, /mosaic/info.

#include "endoscan/core/component.hpp"
#include "endoscan/pcle/gap_bridge.hpp"
#include "endoscan/pcle/mosaicker.hpp"

#include <Eigen/Geometry>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace endoscan::pcle {

/// MosaicStatus values (kOk .. kJump), for per-status counts.
constexpr std::size_t kMosaicStatuses = static_cast<std::size_t>(MosaicStatus::kJump) + 1;

/// A thin DDS shell around Mosaicker. Every /pcle/image (sensor data) is processed on the
/// executor's subscription callback and answered by exactly one endoscan_msgs/MosaicShift on
/// /mosaic/shift (reliable), stamped with the image's stamp, in micrometres of the mosaic
/// frame mosaic_<region_id>: also a frame of the wrong encoding or size, which gets
/// valid = false (position held) so the Kalman filter sees that a frame came and was unusable,
/// plus a throttled warning saying what to check. mono8 frames are used as they are (no
/// copy); mono16 frames are reduced to 8 bits by dropping the low byte (>> 8, full 16-bit
/// range assumed), other encodings are rejected. A timer at image_rate_hz publishes the
/// canvas on /mosaic/image (mono8, downscaled by an integer factor so neither side exceeds
/// image_max_px; never-visited pixels are 0, as MosaicCanvas::image() gives them) and
/// /mosaic/info describing that published image, only when something changed, and once more
/// when a region closes. A ScanRequest COMMAND_NEW_REGION (or COMMAND_START naming another
/// region) closes the region and starts an empty one; so does a /scan/status in GLOBAL or
/// LOCAL naming another region, because a request sent before discovery reached this
/// participant never arrives, and the executive's 10 Hz status does. While that status says
/// the executive is moving the probe, a COMMAND_START for another region is ignored, as the
/// executive ignores it, so a refused request cannot close the mosaic being scanned. The origin pose T_C^I = T_C^D * T_D^I is taken from /probe/camera_pose at
/// the region's first valid frame (T_D^I a rotation by image_rotation_deg about the probe
/// axis z_D). With save_dir set, a closing region and the stopping component write the
/// full-resolution canvas (PNG) and its geometry (YAML); nothing is reloaded at start.
class MosaickerComponent : public core::Component {
 public:
  MosaickerComponent(core::Node& node, const core::Params& params);
  ~MosaickerComponent() override;
  MosaickerComponent(const MosaickerComponent&) = delete;
  MosaickerComponent& operator=(const MosaickerComponent&) = delete;

 private:
  /// Counts of the current region, for its close line and its YAML.
  struct RegionStats {
    std::uint64_t frames = 0;
    std::uint64_t valid = 0;
    std::int64_t newest_stamp_ns = 0;
    std::int64_t first_valid_stamp_ns = -1;  ///< -1: no valid frame yet
    cv::Point2d min_px{0.0, 0.0};
    cv::Point2d max_px{0.0, 0.0};
  };
  /// Counts since the last summary line.
  struct PeriodStats {
    std::uint64_t frames = 0;
    std::uint64_t valid = 0;
    std::uint64_t bad_input = 0;
    std::uint64_t predicted = 0;  ///< frames given a camera-predicted position across a gap
    std::uint64_t unchecked = 0;  ///< frames with no recent camera pose to check them by
    std::array<std::uint64_t, kMosaicStatuses> by_status{};
    double cost_ms_sum = 0.0;
    double cost_ms_max = 0.0;
    double pose_lag_ms_sum = 0.0;  ///< frame stamp minus the newest camera pose, over lag_frames
    double pose_lag_ms_max = 0.0;
    std::uint64_t lag_frames = 0;
  };
  MosaickerOptions declare_options(const core::Params& params);
  void declare_outputs(const core::Params& params);
  void on_image(const sensor_msgs::msg::Image& msg);
  void record_pose_lag(std::int64_t stamp_ns);
  void warn_bad_input(const std::string& why);
  void predict_across_gap(cv::Point2d predicted_px);  ///< predicted_px: the bridge's estimate
  void publish_shift(const MosaicStep& step, std::int64_t stamp_ns);
  void track_region(const MosaicStep& step);
  void on_request(const endoscan_msgs::msg::ScanRequest& msg);
  void on_status(const endoscan_msgs::msg::ScanStatus& msg);
  void switch_region(const std::string& region_id);
  bool executive_moving() const;
  void on_camera_pose(const geometry_msgs::msg::PoseStamped& msg);
  void take_origin_pose();
  void publish_mosaic();
  void fill_info(const cv::Mat& image, int factor);
  void start_region(const std::string& region_id);
  void close_region();
  void save_region() const;
  std::string region_yaml(cv::Size canvas_px) const;
  cv::Point2d extent_um() const;
  void log_summary();

  core::Node& node_;
  Mosaicker mosaicker_;
  std::string region_id_;
  std::string frame_id_;                 ///< "mosaic_<region_id>"
  int regions_started_ = 0;
  int image_max_px_ = 2048;
  double image_rate_hz_ = 5.0;
  double origin_pose_max_age_s_ = 0.1;
  double camera_gate_um_ = 100.0;
  double image_rotation_deg_ = 0.0;
  double stats_period_s_ = 10.0;
  std::string save_dir_;
  Eigen::Isometry3d T_tip_image_ = Eigen::Isometry3d::Identity();  ///< T_D^I
  RegionStats region_;
  PeriodStats period_;
  bool bad_warned_ = false;              ///< the first bad frame warns, later ones go to the summary
  std::string last_bad_reason_;
  bool changed_ = false;                 ///< something to publish on the next tick
  GapBridge bridge_;                     ///< recent /probe/camera_pose, the camera's track in the mosaic
  std::optional<Eigen::Isometry3d> origin_pose_;  ///< T_C^I of the current region
  cv::Mat mono8_;                        ///< mono16 conversion buffer, reused
  endoscan_msgs::msg::MosaicShift shift_msg_;  ///< reused per frame
  endoscan_msgs::msg::MosaicInfo info_msg_;
  sensor_msgs::msg::Image image_msg_;
  std::chrono::steady_clock::time_point last_summary_;
  std::string executive_state_;          ///< newest /scan/status state
  std::chrono::steady_clock::time_point executive_state_time_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::MosaicShift>> shift_pub_;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::Image>> image_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::MosaicInfo>> info_pub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::Image>> image_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::ScanRequest>> request_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::ScanStatus>> status_sub_;
  std::shared_ptr<core::Subscription<geometry_msgs::msg::PoseStamped>> pose_sub_;
  std::shared_ptr<core::Timer> publish_timer_, stats_timer_;
};

/// The pixels of a mono8 or mono16 sensor_msgs/Image as CV_8UC1: mono8 as a view of the
/// message's buffer (no copy), mono16 reduced into `buffer` by >> 8 (big- or little-endian as
/// the message says). Fails, naming what to check, on another encoding or a buffer that does
/// not hold height x step bytes.
core::Status image_msg_to_mono8(const sensor_msgs::msg::Image& msg, cv::Mat* buffer, cv::Mat* out);

}  // namespace endoscan::pcle
