#include "marker_tracker_component.hpp"

#include "endoscan/marker/calibration_yaml.hpp"
#include "ros_image.hpp"
#include "surface_msgs.hpp"

#include <chrono>
#include <filesystem>

namespace endoscan::marker {

/// The newest image of each camera not yet processed (stereo pairs by equal stamps).
struct MarkerTrackerComponent::Pending {
  cv::Mat left, right;
  std::int64_t left_stamp_ns = -1, right_stamp_ns = -2;
};

namespace {

using Q = core::QosProfile;

const std::string kDefaultProbeTipFile = std::string(ENDOSCAN_SOURCE_DIR) + "/config/calib/probe_tip.yaml";

Marker load_marker(const core::Params& params) {
  const std::string path = params.declare("marker_file", std::string(ENDOSCAN_SOURCE_DIR) + "/config/marker/keydot.yaml",
                                          "Marker geometry (dot centres and diameters in mm), as the sim renders it");
  try {
    return Marker::load(path);
  } catch (const std::invalid_argument& e) {
    throw core::ParameterError(params.node_name() + ": marker_file: " + e.what());
  }
}

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

stereo::StereoCalibration stereo_from_camera_infos(const stereo::CameraCalibration& left,
                                                   const stereo::CameraCalibration& right) {
  stereo::StereoCalibration stereo;
  stereo.left = left;
  stereo.right = right;
  const cv::Vec3d baseline_rect(right.P(0, 3) / right.P(0, 0), right.P(1, 3) / right.P(1, 1), 0.0);
  stereo.R_right_left = right.R.t() * left.R;
  stereo.T_right_left_m = right.R.t() * baseline_rect;
  return stereo;
}

MarkerTrackerComponent::MarkerTrackerComponent(core::Node& node, const core::Params& params)
    : node_(node), marker_(load_marker(params)), pending_(std::make_unique<Pending>()) {
  declare_options(params);
  create_outputs();
  if (calibration_file_.empty()) {
    left_info_sub_ = node.create_subscription<sensor_msgs::msg::CameraInfo>(
        "/stereo/left/camera_info", Q::latched(), [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m, true); });
    right_info_sub_ = node.create_subscription<sensor_msgs::msg::CameraInfo>(
        "/stereo/right/camera_info", Q::latched(), [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m, false); });
  }
  lazy_timer_ = node.create_timer(0.25, [this] { update_subscriptions(); });
}

MarkerTrackerComponent::~MarkerTrackerComponent() = default;

void MarkerTrackerComponent::declare_options(const core::Params& params) {
  TrackerOptions& o = options_;
  o.use_stereo = params.declare("use_stereo", o.use_stereo, "Refine the pose with the right image's dots (needs both cameras)");
  o.pose.min_dots = params.declare("min_dots", o.pose.min_dots, "Fewer identified dots: no pose", core::Range{4, 64});
  o.identifier.min_dots = o.pose.min_dots;
  o.pose.max_rms_px = params.declare("max_reprojection_px", o.pose.max_rms_px,
                                     "Reprojection RMS above this: no pose, px", core::Range{0.05, 20.0});
  o.pose.max_jump_m = 1e-3 * params.declare("max_jump_mm", 1e3 * o.pose.max_jump_m,
                                            "A pose farther than this from the last one is refused, mm", core::Range{0.1, 1000.0});
  o.pose.max_jump_deg = params.declare("max_jump_deg", o.pose.max_jump_deg,
                                       "A pose turned more than this from the last one is refused, deg", core::Range{0.1, 180.0});
  o.max_coast_frames = params.declare("max_coast_frames", o.max_coast_frames,
                                      "Failed frames the track survives before full re-identification", core::Range{0, 100});
  o.detector.block_size_px = params.declare("detector.block_size_px", o.detector.block_size_px,
                                            "Local-mean window of the dot threshold (odd), px", core::Range{3, 301});
  o.detector.threshold_offset_grey = params.declare("detector.threshold_offset_grey", o.detector.threshold_offset_grey,
                                                    "A dot is this much darker than its surround, grey levels", core::Range{1.0, 200.0});
  calibration_file_ = params.declare("calibration_file", "", "Stereo calibration YAML (empty: use the camera_info topics)");
  frame_id_ = params.declare("frame_id", "camera", "Frame of the published poses (the left optical frame)");
  if (core::Status valid = validate_tracker_options(options_); !valid) {
    throw core::ParameterError(params.node_name() + ": " + valid.message());
  }
  if (!calibration_file_.empty()) {
    stereo::StereoCalibration calibration;
    if (core::Status read = stereo::read_stereo_calibration(calibration_file_, &calibration); !read) {
      throw core::ParameterError(params.node_name() + ": calibration_file: " + read.message());
    }
    calibration_ = calibration;
  }
  load_probe_tip(params);
}

void MarkerTrackerComponent::load_probe_tip(const core::Params& params) {
  const std::string path = params.declare("probe_tip_file", kDefaultProbeTipFile,
                                          "T_M^D from `endoscan calibrate probe-tip` (empty: publish no /probe/camera_pose)");
  if (path.empty()) return;
  if (path == kDefaultProbeTipFile && !std::filesystem::exists(path)) {
    node_.log().warn("probe_tip_file: {} does not exist, so /probe/camera_pose is not published; run "
                     "`endoscan calibrate probe-tip` to make it", path);
    return;
  }
  ProbeTipCalibration probe_tip;
  if (core::Status read = read_probe_tip_calibration(path, &probe_tip); !read) {
    throw core::ParameterError(params.node_name() + ": probe_tip_file: " + read.message());
  }
  T_marker_tip_ = probe_tip.T_marker_tip;
}

void MarkerTrackerComponent::create_outputs() {
  marker_pub_ = node_.create_publisher<geometry_msgs::msg::PoseStamped>("/probe/marker_pose", Q::sensor_data());
  camera_pub_ = node_.create_publisher<geometry_msgs::msg::PoseStamped>("/probe/camera_pose", Q::sensor_data());
  camera_cov_pub_ = node_.create_publisher<geometry_msgs::msg::PoseWithCovarianceStamped>(
      "/probe/camera_pose_with_covariance", Q::sensor_data());
  status_pub_ = node_.create_publisher<endoscan_msgs::msg::MarkerStatus>("/probe/marker_status", Q::default_profile());
}

void MarkerTrackerComponent::on_camera_info(const sensor_msgs::msg::CameraInfo& msg, bool left) {
  const stereo::CameraCalibration info = stereo::from_camera_info_msg(msg, left ? "left" : "right");
  std::optional<stereo::CameraCalibration>& slot = left ? left_info_ : right_info_;
  // Drivers republish camera_info with every frame: rebuild only when the camera changes.
  if (slot && slot->K == info.K && slot->D == info.D && slot->P == info.P && slot->R == info.R &&
      slot->width_px == info.width_px && slot->height_px == info.height_px) {
    return;
  }
  slot = info;
  if (!left_info_ || (options_.use_stereo && !right_info_)) return;
  calibration_ = right_info_ ? stereo_from_camera_infos(*left_info_, *right_info_)
                             : stereo::StereoCalibration{*left_info_, *left_info_, cv::Matx33d::eye(), {0.0, 0.0, 0.0}, 0.0};
  tracker_ready_ = false;
}

bool MarkerTrackerComponent::has_listeners() const {
  return marker_pub_->matched_count() > 0 || camera_pub_->matched_count() > 0 ||
         camera_cov_pub_->matched_count() > 0 || status_pub_->matched_count() > 0;
}

void MarkerTrackerComponent::update_subscriptions() {
  if (!has_listeners()) {
    if (left_sub_) node_.log().info("nobody listens to /probe/*: image subscriptions dropped");
    left_sub_.reset();
    right_sub_.reset();
    return;
  }
  if (left_sub_) return;
  left_sub_ = node_.create_subscription<sensor_msgs::msg::Image>(
      "/stereo/left/image_raw", Q::sensor_data(), [this](const sensor_msgs::msg::Image& m) { on_image(m, true); });
  if (options_.use_stereo) {
    right_sub_ = node_.create_subscription<sensor_msgs::msg::Image>(
        "/stereo/right/image_raw", Q::sensor_data(), [this](const sensor_msgs::msg::Image& m) { on_image(m, false); });
  }
}

void MarkerTrackerComponent::on_image(const sensor_msgs::msg::Image& msg, bool left) {
  cv::Mat image;
  const std::int64_t stamp_ns = core::from_time_msg(msg.header().stamp());
  if (core::Status s = stereo::from_image_msg(msg, &image); !s) {
    if (left) report_bad_image(s.message(), stamp_ns);
    return;
  }
  Pending& p = *pending_;
  if (!options_.use_stereo) {
    process(image, cv::Mat(), stamp_ns);
    return;
  }
  if (left) {
    // A left image still waiting means its right partner never came: track it alone.
    if (p.left_stamp_ns >= 0 && p.left_stamp_ns != stamp_ns) process(p.left, cv::Mat(), p.left_stamp_ns);
    p.left = image;
    p.left_stamp_ns = stamp_ns;
  } else {
    p.right = image;
    p.right_stamp_ns = stamp_ns;
  }
  if (p.left_stamp_ns != p.right_stamp_ns) return;
  process(p.left, p.right, stamp_ns);
  *pending_ = Pending();
}

core::Status MarkerTrackerComponent::ensure_tracker() {
  if (tracker_ready_) return core::Status::ok();
  if (!calibration_) {
    return core::Status::error("no camera calibration yet: set calibration_file or publish /stereo/left/camera_info");
  }
  if (core::Status s = tracker_.init(marker_, *calibration_, options_); !s) return s;
  tracker_ready_ = true;
  return core::Status::ok();
}

void MarkerTrackerComponent::process(const cv::Mat& left, const cv::Mat& right, std::int64_t stamp_ns) {
  const auto start = std::chrono::steady_clock::now();
  MarkerObservation observation;
  if (core::Status ready = ensure_tracker(); !ready) {
    observation.status = TrackStatus::kNotInitialised;
    observation.message = ready.message();
  } else {
    observation = tracker_.track(left, right);
  }
  if (options_.use_stereo && right.empty() && !right_missing_logged_) {
    node_.log().warn("no right image with the left one's stamp: tracking with the left image alone; is "
                     "/stereo/right/image_raw published with the same stamps?");
    right_missing_logged_ = true;
  }
  if (observation.pose_valid()) publish_pose(observation, stamp_ns);
  publish_status(observation, stamp_ns, elapsed_ms(start));
  log_state_change(observation);
}

void MarkerTrackerComponent::report_bad_image(const std::string& why, std::int64_t stamp_ns) {
  MarkerObservation observation;
  observation.status = TrackStatus::kBadImage;
  observation.message = "left image unusable: " + why;
  publish_status(observation, stamp_ns, 0.0);
  log_state_change(observation);
}

void MarkerTrackerComponent::publish_pose(const MarkerObservation& observation, std::int64_t stamp_ns) {
  marker_pub_->publish(geometry::to_pose_stamped(observation.T_camera_marker, stamp_ns, frame_id_));
  if (!T_marker_tip_) return;
  const Eigen::Isometry3d T_camera_tip = observation.T_camera_marker * *T_marker_tip_;
  camera_pub_->publish(geometry::to_pose_stamped(T_camera_tip, stamp_ns, frame_id_));
  const geometry::Covariance6d covariance =
      geometry::compose_covariance(observation.T_camera_marker, observation.covariance, *T_marker_tip_);
  camera_cov_pub_->publish(geometry::to_pose_with_covariance_stamped(T_camera_tip, covariance, stamp_ns, frame_id_));
}

void MarkerTrackerComponent::publish_status(const MarkerObservation& observation, std::int64_t stamp_ns,
                                            double processing_ms) {
  endoscan_msgs::msg::MarkerStatus status;
  status.header().stamp(core::to_time_msg(stamp_ns));
  status.header().frame_id(frame_id_);
  status.state(track_status_name(observation.status));
  status.pose_valid(observation.pose_valid());
  status.dots_used(static_cast<std::uint32_t>(std::max(0, observation.dots_used)));
  status.dots_total(static_cast<std::uint32_t>(marker_.dots().size()));
  status.reprojection_rms_px(observation.pose_valid() ? observation.reprojection_rms_px : 0.0);
  status.used_stereo(observation.used_stereo);
  status.processing_ms(processing_ms);
  status.message(observation.message);
  status_pub_->publish(status);
}

void MarkerTrackerComponent::log_state_change(const MarkerObservation& observation) {
  if (observation.status == last_status_) return;
  const bool was_valid = last_status_ == TrackStatus::kTracking || last_status_ == TrackStatus::kReacquired;
  last_status_ = observation.status;
  if (observation.pose_valid()) {
    if (!was_valid) node_.log().info("marker pose: {} ({} dots)", track_status_name(observation.status), observation.dots_used);
    return;
  }
  node_.log().warn("no marker pose: {}: {}", track_status_name(observation.status), observation.message);
}

}  // namespace endoscan::marker
