#pragma once
/// @file viewer_component.hpp
/// The `viewer` component: the surgeon's views in a web page, and the AR overlay as topics.

#include "endoscan/core/component.hpp"
#include "endoscan/viewer/ar_overlay.hpp"
#include "endoscan/viewer/web_server.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace endoscan::viewer {

/// Binary WebSocket messages start with one of these bytes, then a float64 (little-endian)
/// stamp in ms since the epoch (for the camera view: the wall clock when the pCLE frame drawn
/// on it arrived, so that the page can measure the delay to its paint), then the payload.
enum class Channel : std::uint8_t { kCamera = 1, kMosaic = 2, kFusion = 3, kSurface = 4 };

/// A thin shell around WebServer and overlay_on_plane(). It serves web_dir at address:port
/// and pushes to every browser: the left camera image with the current pCLE frame drawn onto
/// the probe marker's plane (JPEG, camera_rate_hz), the mosaic (JPEG, mosaic_rate_hz), the
/// fused cloud and the surface (float32 points, when they change, at most cloud_rate_hz) and
/// the scan status (JSON). The same overlay, on both cameras, goes out as
/// /ar/left/image_raw and /ar/right/image_raw while someone subscribes. A click in the page
/// comes back as {"type":"pick","u":..,"v":..,"pattern":"spiral"|"raster","width_mm":..}
/// and is sent as a ScanRequest (COMMAND_START at that left-image pixel); a malformed
/// message is logged with the reason and answered on the "notice" channel. Nothing is encoded
/// for the browsers while none is connected, and a slow browser only gets fewer frames.
class ViewerComponent : public core::Component {
 public:
  ViewerComponent(core::Node& node, const core::Params& params);
  ~ViewerComponent() override;
  ViewerComponent(const ViewerComponent&) = delete;
  ViewerComponent& operator=(const ViewerComponent&) = delete;

  /// The bound port (useful with port 0).
  int port() const { return server_.port(); }

 private:
  struct CameraView {
    cv::Mat image;                                ///< bgr8
    std::int64_t stamp_ns = 0;
    std::optional<Eigen::Matrix3d> K;             ///< from camera_info (P's left 3x3)
    std::optional<Eigen::Vector3d> offset_m;      ///< the right camera: P's 4th column / fx
  };

  WebServerOptions declare_server(const core::Params& params);
  void subscribe();
  bool watched() const;
  void on_camera(const sensor_msgs::msg::Image& msg, CameraView* view);
  void on_camera_info(const sensor_msgs::msg::CameraInfo& msg, CameraView* view);
  void on_marker(const geometry_msgs::msg::PoseStamped& msg);
  void on_pcle(const sensor_msgs::msg::Image& msg);
  void on_mosaic(const sensor_msgs::msg::Image& msg);
  void on_cloud(const sensor_msgs::msg::PointCloud2& msg, Channel channel);
  void on_status(const endoscan_msgs::msg::ScanStatus& msg);
  void on_browser(const std::string& text);
  core::Status pick_request(const std::string& text, endoscan_msgs::msg::ScanRequest* request);
  void start_server();
  void send_views();
  cv::Mat overlaid(const CameraView& view) const;
  void publish_ar(const CameraView& view, core::Publisher<sensor_msgs::msg::Image>& pub);
  void send_jpeg(Channel channel, const cv::Mat& image, std::int64_t stamp_ns);
  void notice(const std::string& text);
  void log_summary();

  core::Node& node_;
  WebServer server_;
  OverlayOptions overlay_;
  int jpeg_quality_ = 80;
  std::size_t max_cloud_points_ = 200000;
  double cloud_period_s_ = 2.0;
  double mosaic_period_s_ = 0.5;
  std::string default_pattern_ = "spiral";
  double default_width_mm_ = 1.5;
  std::atomic<int> picks_{0};
  std::atomic<int> bad_messages_{0};
  mutable std::mutex mutex_;  ///< the latest data (executor thread) against the server's requests
  CameraView left_, right_;
  std::optional<Eigen::Isometry3d> T_camera_marker_;
  std::int64_t marker_stamp_ns_ = 0;
  cv::Mat pcle_;
  std::int64_t pcle_stamp_ns_ = 0;
  cv::Mat mosaic_;
  std::int64_t mosaic_stamp_ns_ = 0;
  bool mosaic_changed_ = false;
  std::int64_t last_mosaic_sent_ns_ = 0;
  std::int64_t last_cloud_sent_ns_ = 0;
  std::shared_ptr<const std::string> pending_cloud_[2];  ///< [0] the fused cloud, [1] the surface
  bool surface_dirty_ = false;
  std::uint64_t browsers_seen_ = 0;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::Image>> ar_left_pub_, ar_right_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::ScanRequest>> request_pub_;
  std::vector<std::shared_ptr<void>> subscriptions_;
  WebServerOptions server_options_;
  bool server_started_ = false;
  std::shared_ptr<core::Timer> send_timer_;
  std::shared_ptr<core::Timer> stats_timer_;
};

}  // namespace endoscan::viewer
