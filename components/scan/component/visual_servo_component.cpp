#include "visual_servo_component.hpp"

#include "depth_servo_shell.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/scan/checks.hpp"
#include "endoscan/scan/pose_interpolation.hpp"
#include "endoscan/scan/servo_transforms.hpp"

#include <algorithm>
#include <limits>

namespace endoscan::scan {
namespace {

using Q = core::QosProfile;
constexpr std::int64_t kReportPeriodNs = 1'000'000'000;
const std::string kCalibDir = std::string(ENDOSCAN_SOURCE_DIR) + "/config/calib/";

[[noreturn]] void reject(const core::Params& params, const std::string& key, const std::string& why) {
  throw core::ParameterError(params.node_name() + ": " + key + ": " + why);
}

std::string decision_text(const SafetyDecision& decision) {
  if (decision.action == SafetyAction::kPass) return "pass";
  return std::string(to_string(decision.action)) + ": " + to_string(decision.reason) +
         (decision.message.empty() ? "" : " (" + decision.message + ")");
}

}  // namespace

VisualServoComponent::VisualServoComponent(core::Node& node, const core::Params& params)
    : node_(node), depth_(std::make_unique<DepthServoShell>(params)) {
  declare_law(params);
  declare_safety(params);
  rate_hz_ = params.declare("rate_hz", rate_hz_, "Control rate: servo_cp commands per second, Hz", core::Range{10.0, 1000.0});
  stats_period_s_ = params.declare("stats_period_s", stats_period_s_, "Period of the one-line summary, s",
                                   core::Range{0.1, 3600.0});
  servo_cp_pub_ = node.create_publisher<geometry_msgs::msg::PoseStamped>("/PSM1/servo_cp", Q::command());
  status_pub_ = node.create_publisher<crtk_msgs::msg::StringStamped>("/servo/status", Q::default_profile());
  subscribe();
  control_timer_ = node.create_timer(1.0 / rate_hz_, [this] { step(); });
  stats_timer_ = node.create_timer(stats_period_s_, [this] { log_summary(); });
  node.log().info("visual servo ready: mode {}, correction time constant {} s, {} Hz; limits {} mm / {} deg per command, penetration {} mm, "
                  "box margin {} mm; depth servo {}",
                  to_string(law_.options().mode), correction_time_constant_s(), rate_hz_, supervisor_.options().max_step_mm,
                  supervisor_.options().max_step_deg, supervisor_.options().max_penetration_mm, box_margin_mm_,
                  depth_->enabled() ? "on" : "off");
}

VisualServoComponent::~VisualServoComponent() = default;

void VisualServoComponent::declare_law(const core::Params& params) {
  ServoLawOptions options;
  const std::string mode = params.declare("mode", "vs", "vs: visual servoing on /probe/pose; km: kinematics only");
  const auto parsed = parse_servo_mode(mode);
  if (!parsed) reject(params, "mode", "'" + mode + "' is neither vs nor km");
  options.mode = *parsed;
  CameraCorrectionOptions correction;
  correction.time_constant_s = params.declare("correction_time_constant_s", correction.time_constant_s,
                                              "Low-pass of the camera's correction of the kinematics (VS), s",
                                              core::Range{0.01, 10.0});
  contact_time_constant_s_ = params.declare("contact_time_constant_s", contact_time_constant_s_,
                                            "The same in the local scan (longer keeps the camera's depth noise out, shorter follows the arm's "
                                            "changing error in plane), s",
                                            core::Range{0.01, 100.0});
  if (core::Status s = correction_.configure(correction); !s) reject(params, "correction_time_constant_s", s.message());
  correction_time_constant_ = correction.time_constant_s;
  marker::HandEyeCalibration hand_eye;
  const std::string hand_eye_file = params.declare("hand_eye_file", kCalibDir + "hand_eye.yaml",
                                                   "Hand-eye calibration: T_E^M and T_C^B (endoscan calibrate hand-eye)");
  if (core::Status s = marker::read_hand_eye_calibration(hand_eye_file, &hand_eye); !s) {
    reject(params, "hand_eye_file", s.message());
  }
  marker::ProbeTipCalibration tip;
  const std::string tip_file = params.declare("probe_tip_file", kCalibDir + "probe_tip.yaml",
                                              "Probe-tip calibration: T_M^D (endoscan calibrate probe-tip)");
  if (core::Status s = marker::read_probe_tip_calibration(tip_file, &tip); !s) reject(params, "probe_tip_file", s.message());
  ServoCalibration calibration;
  calibration.T_effector_marker = hand_eye.result.T_ee_marker;
  calibration.T_marker_tip = tip.T_marker_tip;
  calibration.T_base_camera = hand_eye.result.T_camera_base.inverse();
  T_base_camera_ = calibration.T_base_camera;
  if (core::Status s = law_.configure(options, calibration); !s) reject(params, "hand_eye_file", s.message());
}

void VisualServoComponent::declare_safety(const core::Params& params) {
  SafetyOptions o;
  o.max_step_mm = params.declare("max_step_mm", o.max_step_mm, "Largest end-effector translation per command, mm",
                                 core::Range{0.001, 20.0});
  o.max_step_deg = params.declare("max_step_deg", o.max_step_deg, "Largest end-effector rotation per command, deg",
                                  core::Range{0.001, 45.0});
  o.max_penetration_mm = params.declare("max_penetration_mm", o.max_penetration_mm,
                                        "Deepest the tip may go below the path's deepest pose along its probe axis, mm",
                                        core::Range{0.0, 20.0});
  const std::string policy = params.declare("outside_box", "clamp", "clamp: slide along the box; hold: send nothing");
  if (policy != "clamp" && policy != "hold") reject(params, "outside_box", "'" + policy + "' is neither clamp nor hold");
  o.outside_box = policy == "clamp" ? BoxPolicy::kClamp : BoxPolicy::kHold;
  box_margin_mm_ = params.declare("box_margin_mm", box_margin_mm_,
                                  "The workspace box is the path's bounding box grown by this, mm", core::Range{0.5, 100.0});
  o.pose_timeout_ms = params.declare("pose_timeout_ms", o.pose_timeout_ms, "Hold when /probe/pose is older, ms",
                                     core::Range{1.0, 10000.0});
  o.tracking_timeout_ms = params.declare("tracking_timeout_ms", o.tracking_timeout_ms,
                                         "Hold when the marker has not been tracked for this long, ms",
                                         core::Range{1.0, 10000.0});
  o.measured_cp_timeout_ms = params.declare("measured_cp_timeout_ms", o.measured_cp_timeout_ms,
                                            "Hold when /PSM1/measured_cp is older, ms", core::Range{1.0, 10000.0});
  const bool visual = law_.options().mode == ServoMode::kVisual;
  o.watch_pose = visual;
  o.watch_tracking = visual;
  o.T_ee_tip = law_.T_effector_tip();
  if (core::Status s = supervisor_.configure(o); !s) reject(params, "max_step_mm", s.message());
}

void VisualServoComponent::subscribe() {
  core::Node& n = node_;
  path_sub_ = n.create_subscription<nav_msgs::msg::Path>("/servo/path", Q::latched(),
                                                          [this](const nav_msgs::msg::Path& m) { on_path(m); });
  pose_sub_ = n.create_subscription<geometry_msgs::msg::PoseWithCovarianceStamped>(
      "/probe/pose", Q::default_profile().with_depth(1),
      [this](const geometry_msgs::msg::PoseWithCovarianceStamped& m) { on_pose(m); });
  measured_sub_ = n.create_subscription<geometry_msgs::msg::PoseStamped>(
      "/PSM1/measured_cp", Q::default_profile().with_depth(1),
      [this](const geometry_msgs::msg::PoseStamped& m) { on_measured_cp(m); });
  state_sub_ = n.create_subscription<crtk_msgs::msg::OperatingState>(
      "/PSM1/operating_state", Q::latched(), [this](const crtk_msgs::msg::OperatingState& m) { on_operating_state(m); });
  stop_sub_ = n.create_subscription<endoscan_msgs::msg::SafetyStop>(
      "/safety/stop", Q::latched().with_depth(10), [this](const endoscan_msgs::msg::SafetyStop& m) { on_safety_stop(m); });
  scan_status_sub_ = n.create_subscription<endoscan_msgs::msg::ScanStatus>(
      "/scan/status", Q::default_profile(), [this](const endoscan_msgs::msg::ScanStatus& m) { on_scan_status(m); });
  marker_sub_ = n.create_subscription<endoscan_msgs::msg::MarkerStatus>(
      "/probe/marker_status", Q::default_profile(),
      [this](const endoscan_msgs::msg::MarkerStatus& m) { on_marker_status(m); });
  if (depth_->enabled()) {
    pcle_sub_ = n.create_subscription<sensor_msgs::msg::Image>(
        "/pcle/image", Q::sensor_data().with_depth(20), [this](const sensor_msgs::msg::Image& m) { on_pcle_image(m); });
  }
}

void VisualServoComponent::on_path(const nav_msgs::msg::Path& msg) {
  std::vector<std::int64_t> stamps;
  std::vector<Eigen::Isometry3d> poses;
  if (core::Status s = geometry::from_path_msg(msg, &poses, &stamps); !s) {
    node_.log().error("/servo/path rejected, holding: {}", s.message());
    path_.clear();
    return;
  }
  path_stamp_ns_ = core::from_time_msg(msg.header().stamp());
  if (poses.empty()) {
    path_.clear();
    return;
  }
  if (core::Status s = path_.set(stamps, poses); !s) {
    node_.log().error("/servo/path rejected, holding: {}", s.message());
    path_.clear();
    return;
  }
  set_region_from_path();
  if (supervisor_.status().stopped) {
    correction_.reset();
    if (core::Status s = supervisor_.reset(); !s) node_.log().warn("new path, still stopped: {}", s.message());
  }
}

// The box around everything the path visits (and where the tip is now), in the camera's axes;
// the penetration plane through the deepest pose along the final pose's probe axis.
void VisualServoComponent::set_region_from_path() {
  Eigen::AlignedBox3d box;
  for (const auto& pose : path_.poses()) box.extend(pose.translation());
  if (pose_) box.extend(pose_->translation());
  const Eigen::Vector3d axis = path_.poses().back().linear().col(2);
  Eigen::Vector3d deepest = path_.poses().back().translation();
  for (const auto& pose : path_.poses()) {
    if (axis.dot(pose.translation()) > axis.dot(deepest)) deepest = pose.translation();
  }
  SafetyRegion region;
  region.id = "path";
  region.T_base_box = T_base_camera_ * Eigen::Translation3d(box.center());
  region.half_extents_mm = box.sizes() * 500.0 + Eigen::Vector3d::Constant(box_margin_mm_);
  region.surface_point_m = T_base_camera_ * deepest;
  region.inward_normal = T_base_camera_.linear() * axis;
  if (core::Status s = supervisor_.set_region(region); !s) node_.log().error("workspace region not set: {}", s.message());
}

void VisualServoComponent::on_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg) {
  Eigen::Isometry3d pose;
  if (core::Status s = geometry::from_pose_msg(msg.pose().pose(), &pose); !s) {
    ++bad_inputs_;
    return;
  }
  pose_ = pose;
  supervisor_.feed_pose(core::from_time_msg(msg.header().stamp()));
}

void VisualServoComponent::on_measured_cp(const geometry_msgs::msg::PoseStamped& msg) {
  Eigen::Isometry3d pose;
  if (core::Status s = geometry::from_pose_msg(msg.pose(), &pose); !s) {
    ++bad_inputs_;
    return;
  }
  const std::int64_t stamp_ns = core::from_time_msg(msg.header().stamp());
  if (!supervisor_.feed_measured_cp(pose, stamp_ns)) return;
  measured_cp_ = pose;
  if (local_phase_ && depth_->enabled()) feed_depth_measurement(pose, stamp_ns);
}

// The tip's kinematic insertion along the probe axis since the local scan began: the depth
// servo corrects its prediction of each frame's depth with it. It is the arm's own motion, the
// camera correction's included (the correction moves the kinematic target as it adapts); the
// servo takes the difference from its own commands as the model's bias and commands less it.
void VisualServoComponent::feed_depth_measurement(const Eigen::Isometry3d& T_base_ee, std::int64_t stamp_ns) {
  const Eigen::Isometry3d tip = T_base_camera_.inverse() * T_base_ee * law_.T_effector_tip();
  if (!depth_reference_) depth_reference_ = tip;
  depth_->add_measured_offset(stamp_ns, (depth_reference_->inverse() * tip).translation().z() * 1e3);
}

void VisualServoComponent::on_operating_state(const crtk_msgs::msg::OperatingState& msg) {
  supervisor_.feed_robot_state(msg.state(), msg.is_homed(), msg.is_busy());
}

void VisualServoComponent::on_safety_stop(const endoscan_msgs::msg::SafetyStop& msg) {
  const std::string source = msg.source().empty() ? "user" : msg.source();
  if (msg.active()) {
    supervisor_.stop(msg.reason(), source);
    node_.log().warn("/safety/stop from {}: {}; no motion until it is released", source, msg.reason());
  } else if (supervisor_.release(source)) {
    node_.log().info("/safety/stop released by {}; motion resumes with the next path", source);
  }
}

void VisualServoComponent::on_scan_status(const endoscan_msgs::msg::ScanStatus& msg) {
  const bool local = msg.state() == "LOCAL";
  if (local && !local_phase_) {
    depth_->reset();
    depth_offset_m_ = 0.0;
    depth_reference_.reset();
  }
  local_phase_ = local;
}

void VisualServoComponent::on_marker_status(const endoscan_msgs::msg::MarkerStatus& msg) {
  supervisor_.feed_tracking(msg.pose_valid(), core::from_time_msg(msg.header().stamp()));
}

void VisualServoComponent::on_pcle_image(const sensor_msgs::msg::Image& msg) {
  if (local_phase_) depth_->on_image(msg);
}

void VisualServoComponent::step() {
  if (path_.empty()) return;
  const std::int64_t now_ns = node_.now_ns();
  const TimedSample desired = path_.sample(now_ns);
  const std::optional<Eigen::Isometry3d> command = candidate(desired.pose, now_ns);
  if (!command) return;
  const SafetyDecision decision = supervisor_.check(ServoCommand{now_ns, *command}, now_ns);
  report(decision, now_ns);
  if (!decision.sends()) return;
  servo_cp_pub_->publish(geometry::to_pose_stamped(decision.command->T_base_ee, now_ns, "PSM1_base"));
  ++sent_;
}

std::optional<Eigen::Isometry3d> VisualServoComponent::candidate(const Eigen::Isometry3d& desired, std::int64_t now_ns) {
  if (law_.options().mode == ServoMode::kKinematic) {
    Eigen::Isometry3d command;
    if (law_.kinematic_command(desired, &command)) return command;
    return std::nullopt;
  }
  if (!pose_ || !measured_cp_) {
    SafetyDecision waiting;
    waiting.reason = pose_ ? SafetyReason::kStaleMeasuredCp : SafetyReason::kStalePose;
    waiting.message = pose_ ? "no /PSM1/measured_cp yet" : "no /probe/pose yet";
    report(waiting, now_ns);
    return std::nullopt;
  }
  return visual_command(desired);
}

// VS on the low-passed camera correction (camera_correction.hpp says why not the paper's
// per-step form); in LOCAL the depth along the probe axis is the depth servo's, and the
// correction has its own time constant there: 2 s kept the camera's depth noise out but left
// the arm's error, which changes as the wrist's backlash turns over, uncorrected in plane
// (true tip 0.13 mm from the spiral's path); 0.3 s: 0.10 mm, the depth servo taking up what
// the correction moves along the axis (it sees it in the arm's measured insertion).
Eigen::Isometry3d VisualServoComponent::visual_command(const Eigen::Isometry3d& desired) {
  const Eigen::Isometry3d& T_ed = law_.T_effector_tip();
  const Eigen::Isometry3d kinematic_tip = T_base_camera_.inverse() * *measured_cp_ * T_ed;
  const double dt_s = 1.0 / rate_hz_;
  const bool depth = local_phase_ && depth_->enabled();
  if (depth) {
    correction_.update(*pose_, kinematic_tip, dt_s, contact_time_constant_s_);
    depth_offset_m_ += depth_->take_increment_m();
  } else {
    correction_.update(*pose_, kinematic_tip, dt_s);
  }
  const Eigen::Isometry3d target = depth ? desired * Eigen::Translation3d(0.0, 0.0, depth_offset_m_) : desired;
  return T_base_camera_ * correction_.kinematic_target(target) * T_ed.inverse();
}

// Published when the action or reason changes and once a second; logged when they change.
void VisualServoComponent::report(const SafetyDecision& decision, std::int64_t now_ns) {
  const std::string key = std::string(to_string(decision.action)) + to_string(decision.reason);
  const bool changed = key != last_report_;
  if (!changed && now_ns - last_report_ns_ < kReportPeriodNs) return;
  std::string text = decision_text(decision);
  if (local_phase_ && depth_->enabled()) text += "; depth " + depth_->state_text();
  if (changed && decision.action != SafetyAction::kPass && decision.action != SafetyAction::kClamp) {
    node_.log().warn("servo: {}", text);
  }
  last_report_ = key;
  last_report_ns_ = now_ns;
  crtk_msgs::msg::StringStamped msg;
  msg.header().stamp(core::to_time_msg(now_ns));
  msg.string(text);
  status_pub_->publish(msg);
}

void VisualServoComponent::log_summary() {
  if (supervisor_.status().checks == 0) return;
  node_.log().info("{} commands sent; {}; {} bad inputs{}", sent_, supervisor_.status().summary(), bad_inputs_,
                   depth_->enabled() ? "; depth " + depth_->summary() : "");
}

}  // namespace endoscan::scan
