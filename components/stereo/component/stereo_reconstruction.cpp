#include "stereo_reconstruction.hpp"

#include "endoscan/stereo/ply_writer.hpp"
#include "ros_image.hpp"
#include "surface_msgs.hpp"

#include <cmath>

namespace endoscan::stereo {

/// The latest image of each camera while a request waits for a pair.
struct StereoReconstruction::Images {
  cv::Mat left, right;
  std::int64_t left_stamp_ns = -1, right_stamp_ns = -2;
};

namespace {

using Q = core::QosProfile;

}  // namespace

StereoReconstruction::StereoReconstruction(core::Node& node, const core::Params& params)
    : node_(node), images_(std::make_unique<Images>()) {
  declare_options(params);
  cloud_pub_ = node.create_publisher<sensor_msgs::msg::PointCloud2>("/surface/points", Q::latched());
  request_sub_ = node.create_subscription<endoscan_msgs::msg::ScanRequest>(
      "/scan/request", Q::default_profile(), [this](const endoscan_msgs::msg::ScanRequest& msg) {
        if (msg.command() == endoscan_msgs::msg::ScanRequest_Constants::COMMAND_RECONSTRUCT) request("scan request");
      });
  trigger_sub_ = node.create_subscription<std_msgs::msg::Empty>(
      "/surface/trigger", Q::default_profile(), [this](const std_msgs::msg::Empty&) { request("trigger"); });
  if (calibration_file_.empty()) {
    left_info_sub_ = node.create_subscription<sensor_msgs::msg::CameraInfo>(
        "/stereo/left/camera_info", Q::latched(), [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m, true); });
    right_info_sub_ = node.create_subscription<sensor_msgs::msg::CameraInfo>(
        "/stereo/right/camera_info", Q::latched(), [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m, false); });
  }
  timeout_timer_ = node.create_timer(0.2, [this] { check_timeout(); });
  if (params.declare("reconstruct_on_start", false, "Build the surface once as soon as a stereo pair arrives")) {
    request("start");
  }
}

StereoReconstruction::~StereoReconstruction() = default;

void StereoReconstruction::declare_options(const core::Params& params) {
  MatcherOptions& m = options_.matcher;
  // The declared choices admit only names the parser knows.
  (void)parse_matcher_method(params.declare("method", "elas", "Stereo matcher", {"elas", "sgbm"}), &m.method);
  m.preset = params.declare("preset", "robotics", "ELAS parameter set", {"robotics", "middlebury"});
  m.disp_min = params.declare("disp_min", 0, "Smallest disparity searched, px", core::Range{0, 1024});
  m.disp_max = params.declare("disp_max", 127, "Largest disparity searched, px (127 sees the tissue down to 33 mm at a 5 mm baseline)", core::Range{1, 2048});
  m.threads = params.declare("threads", 2, "Matcher worker threads", core::Range{1, 16});
  if (m.disp_min > m.disp_max) throw core::ParameterError(params.node_name() + ": disp_min: must not exceed disp_max");
  SurfaceOptions& s = options_.surface;
  s.stride_px = params.declare("surface.stride_px", s.stride_px, "Use every n-th pixel for the cloud", core::Range{1, 16});
  s.depth_min_m = params.declare("surface.depth_min_m", s.depth_min_m, "Nearest point kept, m", core::Range{0.001, 10.0});
  s.depth_max_m = params.declare("surface.depth_max_m", s.depth_max_m, "Farthest point kept, m", core::Range{0.002, 10.0});
  s.normal_radius_m = params.declare("surface.normal_radius_m", s.normal_radius_m, "Tangent-plane neighbourhood radius, m", core::Range{1e-5, 0.1});
  s.normal_min_neighbours = params.declare("surface.normal_min_neighbours", s.normal_min_neighbours, "Fewer neighbours: point dropped", core::Range{3, 10000});
  if (s.depth_min_m >= s.depth_max_m) throw core::ParameterError(params.node_name() + ": surface.depth_min_m: must be below surface.depth_max_m");
  calibration_file_ = params.declare("calibration_file", "", "Stereo calibration YAML (empty: use the camera_info topics)");
  ply_path_ = params.declare("ply_path", "", "Also write each surface to this PLY file (empty: do not)");
  frame_id_ = params.declare("frame_id", "camera", "Frame of the published cloud (the left optical frame)");
  request_timeout_s_ = params.declare("request_timeout_s", 5.0, "Warn this often while a request waits for a stereo pair, s", core::Range{0.1, 600.0});
  if (!calibration_file_.empty()) {
    StereoCalibration calibration;
    if (core::Status read = read_stereo_calibration(calibration_file_, &calibration); !read) {
      throw core::ParameterError(params.node_name() + ": calibration_file: " + read.message());
    }
    calibration_ = calibration;
  }
}

void StereoReconstruction::request(const char* why) {
  if (request_started_ns_ >= 0) return;  // already waiting: one reconstruction serves both
  node_.log().info("surface requested ({}); waiting for a stereo pair", why);
  request_started_ns_ = node_.now_ns();
  images_ = std::make_unique<Images>();
  if (left_sub_) return;  // still subscribed from the last request
  left_sub_ = node_.create_subscription<sensor_msgs::msg::Image>(
      "/stereo/left/image_raw", Q::sensor_data(), [this](const sensor_msgs::msg::Image& m) { on_image(m, true); });
  right_sub_ = node_.create_subscription<sensor_msgs::msg::Image>(
      "/stereo/right/image_raw", Q::sensor_data(), [this](const sensor_msgs::msg::Image& m) { on_image(m, false); });
}

void StereoReconstruction::on_camera_info(const sensor_msgs::msg::CameraInfo& msg, bool left) {
  (left ? left_info_ : right_info_) = from_camera_info_msg(msg, left ? "left" : "right");
  if (!left_info_ || !right_info_) return;
  StereoCalibration calibration;
  calibration.left = *left_info_;
  calibration.right = *right_info_;
  calibration_ = calibration;
  reconstructor_ = StereoReconstructor();  // new geometry: rebuild the maps on next use
}

void StereoReconstruction::on_image(const sensor_msgs::msg::Image& msg, bool left) {
  if (request_started_ns_ < 0) return;
  cv::Mat image;
  if (core::Status s = from_image_msg(msg, &image); !s) {
    node_.log().error("{} image dropped: {}", left ? "left" : "right", s.message());
    return;
  }
  const std::int64_t stamp_ns = core::from_time_msg(msg.header().stamp());
  (left ? images_->left : images_->right) = image;
  (left ? images_->left_stamp_ns : images_->right_stamp_ns) = stamp_ns;
  if (images_->left_stamp_ns != images_->right_stamp_ns) return;
  reconstruct(images_->left, images_->right, stamp_ns);
}

core::Status StereoReconstruction::ensure_reconstructor() {
  if (reconstructor_.ready()) return core::Status::ok();
  if (!calibration_) return core::Status::error("no calibration yet: set calibration_file or publish /stereo/{left,right}/camera_info");
  return reconstructor_.init(*calibration_, options_);
}

void StereoReconstruction::reconstruct(const cv::Mat& left, const cv::Mat& right, std::int64_t stamp_ns) {
  if (core::Status ready = ensure_reconstructor(); !ready) {
    node_.log().error("cannot reconstruct: {}", ready.message());
    finish_request();
    return;
  }
  Reconstruction result;
  if (core::Status s = reconstructor_.reconstruct(left, right, true, &result); !s) {
    node_.log().error("reconstruction failed: {}", s.message());
    finish_request();
    return;
  }
  cloud_pub_->publish(to_point_cloud2(result.cloud, stamp_ns, frame_id_));
  node_.log().info("surface: {} points (rectify {:.1f} ms, {} {:.1f} ms, normals {:.1f} ms)",
                   result.cloud.points.size(), result.rectify_ms, matcher_method_name(options_.matcher.method),
                   result.match_ms, result.surface_ms);
  if (!ply_path_.empty()) {
    if (core::Status s = write_ply(ply_path_, result.cloud); !s) node_.log().error("PLY export: {}", s.message());
  }
  finish_request();
}

void StereoReconstruction::check_timeout() {
  if (request_started_ns_ < 0) {
    // Dropped here, not in finish_request(): that runs inside an image callback, and a
    // subscription must not be destroyed from within its own callback.
    left_sub_.reset();
    right_sub_.reset();
    return;
  }
  const double waited_s = static_cast<double>(node_.now_ns() - request_started_ns_) * 1e-9;
  if (waited_s < request_timeout_s_ * static_cast<double>(warnings_ + 1)) return;
  ++warnings_;
  // Keep waiting: a surface asked for at start-up must not be lost to a slow camera start.
  node_.log().warn("no stereo pair with equal stamps has arrived in {:.0f} s: is the camera (or the sim) running "
                   "and publishing /stereo/left/image_raw and /stereo/right/image_raw? Still waiting.",
                   waited_s);
}

void StereoReconstruction::finish_request() {
  request_started_ns_ = -1;
  warnings_ = 0;
  images_ = std::make_unique<Images>();
}

}  // namespace endoscan::stereo
