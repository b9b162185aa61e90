#include "stereo_camera_component.hpp"

#include "endoscan/stereo/camera_calibration_yaml.hpp"
#include "endoscan/stereo/frame_checks.hpp"
#include "ros_image.hpp"
#include "surface_msgs.hpp"

#include <chrono>
#include <utility>
#include <vector>

namespace endoscan::stereo {
namespace {

using core::Status;
using Image = sensor_msgs::msg::Image;
using CameraInfo = sensor_msgs::msg::CameraInfo;

const std::vector<std::string> kKindChoices{"two_devices", "side_by_side", "line_interlaced",
                                            "video_files"};

// Without a calibration only the size is known; K, R, P stay zero, which ROS tools read as
// "uncalibrated".
CameraInfoArrays size_only(const cv::Mat& image) {
  CameraInfoArrays info;
  info.width_px = image.cols;
  info.height_px = image.rows;
  info.distortion_model = "";
  return info;
}

// Same shape as the errors of Params::declare, so every start-up error reads alike.
[[noreturn]] void reject(const std::string& node_name, const std::string& key,
                         const std::string& reason) {
  throw core::ParameterError("parameters of " + node_name + ": " + key + ": " + reason);
}

}  // namespace

struct StereoCameraComponent::Publishers {
  std::shared_ptr<core::Publisher<Image>> left, right;
  std::shared_ptr<core::Publisher<CameraInfo>> left_info, right_info;
};

struct StereoCameraComponent::Calibration {
  CameraInfoArrays left, right;
};

StereoCameraComponent::StereoCameraComponent(core::Node& node, const core::Params& params)
    : node_(node), pub_(std::make_unique<Publishers>()) {
  StereoSourceOptions source = declare_source(params);
  declare_output(params);
  create_publishers();
  create_source(std::move(source));
  if (calibration_) publish_camera_info(StereoPair{});
  node.log().info("stereo camera: {} at {:.1f} Hz", source_->describe(), rate_hz_);
  // Capture starts with the node, so `--list-params` and a failed start-up never open devices.
  node.executor().post([this] { thread_ = std::thread([this] { run(); }); });
}

void StereoCameraComponent::declare_output(const core::Params& params) {
  rate_hz_ = params.declare("rate_hz", 25.0,
                            "Stereo pairs published per second (and asked of live cameras)",
                            core::Range{1.0, 120.0});
  retry_period_s_ = params.declare("retry_period_s", 1.0,
                                   "Seconds between attempts to open a missing or lost camera",
                                   core::Range{0.05, 60.0});
  left_frame_id_ = params.declare("left_frame_id", "camera", "frame_id of the left images");
  right_frame_id_ =
      params.declare("right_frame_id", "camera_right", "frame_id of the right images");
  const std::string calibration_file = params.declare(
      "calibration_file", "", "Stereo calibration YAML for camera_info; empty = image size only");
  if (!calibration_file.empty()) load_calibration(calibration_file);
}

void StereoCameraComponent::create_publishers() {
  const auto images = core::QosProfile::sensor_data();
  const auto latched = core::QosProfile::latched();
  pub_->left = node_.create_publisher<Image>("/stereo/left/image_raw", images);
  pub_->right = node_.create_publisher<Image>("/stereo/right/image_raw", images);
  pub_->left_info = node_.create_publisher<CameraInfo>("/stereo/left/camera_info", latched);
  pub_->right_info = node_.create_publisher<CameraInfo>("/stereo/right/camera_info", latched);
}

void StereoCameraComponent::create_source(StereoSourceOptions options) {
  core::Node& node = node_;
  options.rate_hz = rate_hz_;
  options.now_ns = [&node] { return node.now_ns(); };
  ReconnectOptions reconnect;
  reconnect.retry_period_s = retry_period_s_;
  reconnect.log_warning = [&node](const std::string& line) { node.log().warn("{}", line); };
  reconnect.log_info = [&node](const std::string& line) { node.log().info("{}", line); };
  source_ = std::make_unique<ReconnectingSource>(make_stereo_source(options), reconnect);
}

StereoCameraComponent::~StereoCameraComponent() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    running_.store(false);
  }
  source_->interrupt();
  stop_wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

StereoSourceOptions StereoCameraComponent::declare_source(const core::Params& params) const {
  StereoSourceOptions source;
  const std::string kind = params.declare(
      "source.kind", "two_devices",
      "How the views arrive: two_devices, side_by_side, line_interlaced or video_files",
      kKindChoices);
  const std::string& node = params.node_name();
  if (!parse(kind, &source.kind)) reject(node, "source.kind", "unknown kind '" + kind + "'");
  source.left = params.declare("source.left", "/dev/video0",
                               "Left camera (/dev path, index, URL) or video file; the one "
                               "capture of side_by_side and line_interlaced");
  source.right = params.declare("source.right", "/dev/video1",
                                "Right camera or video file (two_devices, video_files)");
  source.loop = params.declare("source.loop", false,
                               "Replay video files from the start when they end");
  source.width_px = params.declare("source.width_px", 0,
                                   "Frame width asked of live cameras; 0 = camera default",
                                   core::Range{0.0, 8192.0});
  source.height_px = params.declare("source.height_px", 0,
                                    "Frame height asked of live cameras; 0 = camera default",
                                    core::Range{0.0, 8192.0});
  if (source.left.empty()) reject(node, "source.left", "must name a camera or a video file");
  const bool two = source.kind == SourceKind::kTwoDevices || source.kind == SourceKind::kVideoFiles;
  if (two && source.right.empty()) {
    reject(node, "source.right", "must name a camera or a video file for " + kind);
  }
  return source;
}

void StereoCameraComponent::load_calibration(const std::string& path) {
  StereoCalibration stereo;
  if (Status status = read_stereo_calibration(path, &stereo); !status) {
    reject(node_.name(), "calibration_file", status.message());
  }
  calibration_ = std::make_unique<Calibration>();
  calibration_->left = to_camera_info_arrays(stereo.left);
  calibration_->right = to_camera_info_arrays(stereo.right);
  node_.log().info("calibration {}: {}x{} px", path, stereo.left.width_px, stereo.left.height_px);
}

void StereoCameraComponent::run() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / rate_hz_));
  auto next = std::chrono::steady_clock::now();
  while (running_.load()) {
    StereoPair pair;
    if (Status status = source_->grab(&pair); !status) {
      handle_failure(status);
      continue;
    }
    publish(pair);
    next += period;
    // After a stall (a camera that came back), start afresh instead of bursting to catch up.
    const auto now = std::chrono::steady_clock::now();
    if (next < now - period) next = now;
    if (!sleep_until(next)) break;
  }
}

void StereoCameraComponent::handle_failure(const Status& status) {
  // Missing and lost cameras were logged by the source, which waits before its next try.
  if (!source_->finished()) return;
  if (!end_logged_) {
    node_.log().info("{}; nothing more to publish (the node stays up)", status.message());
    end_logged_ = true;
  }
  sleep_until(std::chrono::steady_clock::now() + std::chrono::hours(1));
}

void StereoCameraComponent::publish(const StereoPair& pair) {
  const cv::Size left_px = calibration_ ? cv::Size(calibration_->left.width_px,
                                                   calibration_->left.height_px)
                                        : cv::Size();
  const cv::Size right_px = calibration_ ? cv::Size(calibration_->right.width_px,
                                                    calibration_->right.height_px)
                                         : cv::Size();
  if (Status status = check_pair(pair, left_px, right_px); !status) {
    if (!pair_rejected_) node_.log().error("not publishing: {}", status.message());
    pair_rejected_ = true;
    return;
  }
  pair_rejected_ = false;
  // Without a calibration camera_info follows the size, which a reconnected camera may change.
  if (pair.left.size() != info_size_px_) publish_camera_info(pair);
  Image left, right;
  if (!to_image_msg(pair.left, pair.stamp_ns, left_frame_id_, &left) ||
      !to_image_msg(pair.right, pair.stamp_ns, right_frame_id_, &right)) {
    return;  // frame checks admit only bgr8, which always converts
  }
  pub_->left->publish(left);
  pub_->right->publish(right);
}

void StereoCameraComponent::publish_camera_info(const StereoPair& pair) {
  const std::int64_t stamp_ns = pair.left.empty() ? node_.now_ns() : pair.stamp_ns;
  const CameraInfoArrays left = calibration_ ? calibration_->left : size_only(pair.left);
  const CameraInfoArrays right = calibration_ ? calibration_->right : size_only(pair.right);
  pub_->left_info->publish(to_camera_info_msg(left, stamp_ns, left_frame_id_));
  pub_->right_info->publish(to_camera_info_msg(right, stamp_ns, right_frame_id_));
  info_size_px_ = calibration_ ? cv::Size(left.width_px, left.height_px) : pair.left.size();
}

bool StereoCameraComponent::sleep_until(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  stop_wake_.wait_until(lock, deadline, [this] { return !running_.load(); });
  return running_.load();
}

}  // namespace endoscan::stereo
