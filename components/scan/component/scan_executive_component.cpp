#include "scan_executive_component.hpp"

#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/scan/checks.hpp"
#include "endoscan/scan/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>

namespace endoscan::scan {
namespace {

using Q = core::QosProfile;
namespace Request = endoscan_msgs::msg::ScanRequest_Constants;
constexpr double kNsPerS = 1e9;
constexpr double kMmPerM = 1e3;
constexpr std::int64_t kPathLeadNs = 100'000'000;  ///< a path starts this far in the future
constexpr std::int64_t kTipHistoryNs = 1'000'000'000;  ///< tip positions kept for the frames' stamps
constexpr std::int64_t kTipMatchNs = 50'000'000;      ///< a frame's tip: the pose nearest it, this close

std::int64_t seconds_ns(double s) { return static_cast<std::int64_t>(std::llround(s * kNsPerS)); }

bool moving(const std::string& state) { return state == "GLOBAL" || state == "LOCAL" || state == "RETURNING"; }
bool accepts_start(const std::string& state) { return state == "STANDBY" || state == "DONE" || state == "STOPPED"; }

Eigen::Isometry3d along_axis(const Eigen::Isometry3d& pose, double mm) {
  return pose * Eigen::Translation3d(0.0, 0.0, mm / kMmPerM);
}

/// Index of the pose of `poses` nearest `target`, an angle costing what it moves the marker
/// (20 mm off the tip); none if `poses` is empty.
std::optional<std::size_t> nearest_pose(const std::vector<Eigen::Isometry3d>& poses, const Eigen::Isometry3d& target) {
  constexpr double kMmPerRad = 20.0;
  std::optional<std::size_t> nearest;
  double best_cost = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double mm = (poses[i].translation() - target.translation()).norm() * kMmPerM;
    const double rad = Eigen::AngleAxisd(poses[i].linear().transpose() * target.linear()).angle();
    if (mm + kMmPerRad * rad >= best_cost) continue;
    best_cost = mm + kMmPerRad * rad;
    nearest = i;
  }
  return nearest;
}

}  // namespace

ScanExecutiveComponent::ScanExecutiveComponent(core::Node& node, const core::Params& params) : node_(node) {
  declare(params);
  status_pub_ = node.create_publisher<endoscan_msgs::msg::ScanStatus>("/scan/status", Q::default_profile());
  path_pub_ = node.create_publisher<nav_msgs::msg::Path>("/servo/path", Q::latched());
  state_command_pub_ = node.create_publisher<crtk_msgs::msg::StringStamped>("/PSM1/state_command", Q::default_profile());
  subscribe();
  timer_ = node.create_timer(1.0 / options_.status_rate_hz, [this] { tick(); });
  path_pub_->publish(nav_msgs::msg::Path());  // nothing to follow until standby is known
  node.log().info("scan executive ready: global {} mm/s, local {} mm/s, stand-off {} mm; waiting for the PSM",
                  options_.global_speed_mm_s, options_.local_speed_mm_s, options_.approach_standoff_mm);
}

ScanExecutiveComponent::~ScanExecutiveComponent() = default;

void ScanExecutiveComponent::declare(const core::Params& params) {
  ScanExecutiveOptions& o = options_;
  o.enable_robot = params.declare("enable_robot", o.enable_robot, "Enable and home the PSM at start if it is not");
  o.standby_pose = params.declare("standby_pose", o.standby_pose,
                                  "Standby tip pose x y z (m) qx qy qz qw, camera frame; [] = where the probe is at start");
  if (!o.standby_pose.empty()) {
    Eigen::Isometry3d pose;
    if (core::Status s = geometry::pose_from_xyz_quaternion(o.standby_pose, &pose); !s) {
      throw core::ParameterError(params.node_name() + ": standby_pose: " + s.message());
    }
    standby_ = pose;
  }
  o.global_speed_mm_s = params.declare("global_speed_mm_s", o.global_speed_mm_s,
                                       "Tip speed between standby and the scan start, mm/s", core::Range{0.1, 50.0});
  o.local_speed_mm_s = params.declare("local_speed_mm_s", o.local_speed_mm_s,
                                      "Tip speed along the local pattern (a request may override), mm/s",
                                      core::Range{0.05, 10.0});
  o.angular_speed_deg_s = params.declare("angular_speed_deg_s", o.angular_speed_deg_s, "Largest rotation rate, deg/s",
                                         core::Range{0.1, 180.0});
  o.approach_standoff_mm = params.declare("approach_standoff_mm", o.approach_standoff_mm,
                                          "The global trajectory ends this far above the surface; the depth servo "
                                          "finds contact from there, mm",
                                          core::Range{0.0, 5.0});
  o.retract_mm = params.declare("retract_mm", o.retract_mm, "Lift along the probe axis before returning, mm",
                                core::Range{0.0, 20.0});
  o.arrive_tolerance_mm = params.declare("arrive_tolerance_mm", o.arrive_tolerance_mm,
                                         "At a trajectory's end the tip must be this close to its last pose, mm",
                                         core::Range{0.01, 10.0});
  o.arrive_timeout_s = params.declare("arrive_timeout_s", o.arrive_timeout_s,
                                      "... within this long after the planned end, else unreachable, s",
                                      core::Range{0.1, 120.0});
  o.plan_timeout_s = params.declare("plan_timeout_s", o.plan_timeout_s, "Wait this long for the planner's answer, s",
                                    core::Range{0.1, 120.0});
  o.contact_timeout_s = params.declare("contact_timeout_s", o.contact_timeout_s,
                                       "No pCLE contact this long after arriving stops the scan, s",
                                       core::Range{0.5, 600.0});
  o.contact_frames = params.declare("contact_frames", o.contact_frames,
                                    "Valid mosaic shifts within contact_window_s that mean contact", core::Range{1, 1000});
  o.contact_window_s = params.declare("contact_window_s", o.contact_window_s, "See contact_frames, s",
                                      core::Range{0.01, 10.0});
  o.hold_timeout_s = params.declare("hold_timeout_s", o.hold_timeout_s,
                                    "A safety hold of the servo this long stops the scan, s", core::Range{0.05, 60.0});
  o.default_width_mm = params.declare("default_width_mm", o.default_width_mm,
                                      "Scan width when a request gives 0 (as the planner's), mm", core::Range{0.5, 5.0});
  o.fov_um = params.declare("fov_um", o.fov_um, "pCLE field of view, for coverage, um", core::Range{10.0, 5000.0});
  o.status_rate_hz = params.declare("status_rate_hz", o.status_rate_hz, "/scan/status rate (and on change), Hz",
                                    core::Range{1.0, 100.0});
  o.coverage_period_s = params.declare("coverage_period_s", o.coverage_period_s, "Coverage recomputed this often, s",
                                       core::Range{0.05, 60.0});
  o.gap_fill_passes = params.declare("gap_fill_passes", o.gap_fill_passes,
                                     "After the pattern, go back to the gaps where contact was lost this many "
                                     "times at most (0: never)",
                                     core::Range{0, 10});
  o.gap_fill_max_views = params.declare("gap_fill_max_views", o.gap_fill_max_views,
                                        "Most views of one revisit of the gaps", core::Range{1, 500});
  o.gap_view_radius_um = params.declare("gap_view_radius_um", o.gap_view_radius_um,
                                        "A revisit counts this much of each view as covered, leaving the rest of "
                                        "fov_um / 2 for the error of the tip's position, um",
                                        core::Range{5.0, 2500.0});
  o.gap_view_dwell_s = params.declare("gap_view_dwell_s", o.gap_view_dwell_s,
                                      "The probe stays this long at each revisit view, so that the depth servo "
                                      "can find the contact it lost there, s",
                                      core::Range{0.0, 5.0});
  o.gap_margin_um = params.declare("gap_margin_um", o.gap_margin_um,
                                   "The gaps are planned as if each frame covered this much less on every side, "
                                   "for the error of the tip position it is placed at, um",
                                   core::Range{0.0, 1000.0});
  const double planned_radius_um = o.fov_um / 2.0 - o.gap_margin_um;
  if (o.gap_view_radius_um > planned_radius_um) {
    throw core::ParameterError(params.node_name() + ": gap_view_radius_um: " + detail::fixed(o.gap_view_radius_um, 1) +
                               " um is more than fov_um / 2 - gap_margin_um = " + detail::fixed(planned_radius_um, 1) +
                               " um");
  }
}

void ScanExecutiveComponent::subscribe() {
  core::Node& n = node_;
  auto add = [this](auto subscription) { subscriptions_.push_back(subscription); };
  add(n.create_subscription<endoscan_msgs::msg::ScanRequest>(
      "/scan/request", Q::default_profile(), [this](const endoscan_msgs::msg::ScanRequest& m) { on_request(m); }));
  add(n.create_subscription<nav_msgs::msg::Path>("/scan/global_trajectory", Q::latched(),
                                                  [this](const nav_msgs::msg::Path& m) { on_path(m, true); }));
  add(n.create_subscription<nav_msgs::msg::Path>("/scan/trajectory", Q::latched(),
                                                  [this](const nav_msgs::msg::Path& m) { on_path(m, false); }));
  add(n.create_subscription<crtk_msgs::msg::StringStamped>(
      "/scan/plan_result", Q::default_profile(), [this](const crtk_msgs::msg::StringStamped& m) { on_plan_result(m); }));
  add(n.create_subscription<geometry_msgs::msg::PoseWithCovarianceStamped>(
      "/probe/pose", Q::default_profile().with_depth(1),
      [this](const geometry_msgs::msg::PoseWithCovarianceStamped& m) { on_pose(m); }));
  add(n.create_subscription<crtk_msgs::msg::OperatingState>(
      "/PSM1/operating_state", Q::latched(), [this](const crtk_msgs::msg::OperatingState& m) { on_operating_state(m); }));
  add(n.create_subscription<endoscan_msgs::msg::SafetyStop>(
      "/safety/stop", Q::latched().with_depth(10), [this](const endoscan_msgs::msg::SafetyStop& m) { on_safety_stop(m); }));
  add(n.create_subscription<crtk_msgs::msg::StringStamped>(
      "/servo/status", Q::default_profile(), [this](const crtk_msgs::msg::StringStamped& m) { on_servo_status(m); }));
  add(n.create_subscription<endoscan_msgs::msg::MosaicShift>(
      "/mosaic/shift", Q::default_profile().with_depth(20),
      [this](const endoscan_msgs::msg::MosaicShift& m) { on_shift(m); }));
  add(n.create_subscription<sensor_msgs::msg::PointCloud2>(
      "/surface/points", Q::latched(), [this](const sensor_msgs::msg::PointCloud2& m) {
        surface_ready_ = m.width() * m.height() > 0;
      }));
}

void ScanExecutiveComponent::on_request(const endoscan_msgs::msg::ScanRequest& msg) {
  if (msg.command() == Request::COMMAND_ABORT) {
    if (moving(state_)) start_return(true);
    return;
  }
  if (msg.command() == Request::COMMAND_RECONSTRUCT) {
    if (moving(state_)) return;  // the reconstruction component refuses to rebuild mid-scan too
    surface_ready_ = false;
    enter("RECONSTRUCTING", "rebuilding the surface");
    return;
  }
  if (msg.command() != Request::COMMAND_START) return;
  if (!standby_) {
    node_.log().warn("scan request for region '{}' ignored: no standby pose yet ({})", msg.region_id(), message_);
    return;
  }
  if (!accepts_start(state_)) {
    node_.log().warn("scan request for region '{}' ignored: the executive is {} ({}); abort first", msg.region_id(),
                     state_, message_);
    return;
  }
  start_request(msg);
}

// The request waits in plan_ for the planner; scan_ (and /scan/status's region) change only
// when the scan starts or its plan fails, so a status never shows the new region as DONE.
void ScanExecutiveComponent::start_request(const endoscan_msgs::msg::ScanRequest& msg) {
  plan_ = Plan{};
  plan_.request_stamp_ns = core::from_time_msg(msg.header().stamp());
  Scan& next = plan_.scan;
  next.region_id = msg.region_id().empty() ? "region_" + std::to_string(regions_done_ + 1) : msg.region_id();
  next.raster = msg.pattern() == Request::PATTERN_RASTER;
  next.width_mm = msg.width_mm() > 0.0 ? msg.width_mm() : options_.default_width_mm;
  next.speed_mm_s = msg.speed_mm_s() > 0.0 ? msg.speed_mm_s() : options_.local_speed_mm_s;
  plan_.deadline_ns = node_.now_ns() + seconds_ns(options_.plan_timeout_s);
  message_ = "planning region " + next.region_id;
  publish_status();
  try_start_global();
}

// The planner's answers may overtake the request itself (different topics): they are kept,
// stamped, and matched when both are in.
void ScanExecutiveComponent::on_path(const nav_msgs::msg::Path& msg, bool global) {
  Answer<std::vector<Eigen::Isometry3d>>& answer = global ? answers_.global : answers_.local;
  answer.stamp_ns = core::from_time_msg(msg.header().stamp());
  // A path with a bad pose counts as empty: the plan is refused, never followed in part.
  if (!geometry::from_path_msg(msg, &answer.value)) answer.value.clear();
  try_start_global();
}

void ScanExecutiveComponent::on_plan_result(const crtk_msgs::msg::StringStamped& msg) {
  answers_.result.stamp_ns = core::from_time_msg(msg.header().stamp());
  answers_.result.value = msg.string();
  try_start_global();
}

void ScanExecutiveComponent::try_start_global() {
  const std::int64_t stamp_ns = plan_.request_stamp_ns;
  if (stamp_ns < 0 || answers_.result.stamp_ns != stamp_ns || !accepts_start(state_)) return;
  scan_ = plan_.scan;
  if (answers_.result.value.rfind("ok", 0) != 0) {
    const std::string why = answers_.result.value;
    plan_.request_stamp_ns = -1;
    stop("STOPPED", "region " + scan_.region_id + " not scanned: the planner says " + why);
    return;
  }
  if (answers_.global.stamp_ns != stamp_ns || answers_.local.stamp_ns != stamp_ns) return;
  plan_.request_stamp_ns = -1;
  plan_.global = answers_.global.value;
  plan_.local = answers_.local.value;
  if (plan_.global.empty() || plan_.local.empty()) {
    stop("STOPPED", "region " + scan_.region_id + " not scanned: the planner sent an empty trajectory");
    return;
  }
  scan_.T_camera_start = plan_.local.front();
  std::vector<Eigen::Isometry3d> global = plan_.global;
  global.back() = along_axis(global.back(), -options_.approach_standoff_mm);
  if (!follow(global, options_.global_speed_mm_s)) return;
  outbound_.insert(outbound_.end(), global.begin(), global.end());
  enter("GLOBAL", "to the start of region " + scan_.region_id);
}

void ScanExecutiveComponent::on_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg) {
  Eigen::Isometry3d pose;
  if (!geometry::from_pose_msg(msg.pose().pose(), &pose)) return;
  pose_ = pose;
  const std::int64_t stamp_ns = core::from_time_msg(msg.header().stamp());
  recent_tips_.emplace_back(stamp_ns, pose.translation());
  while (recent_tips_.front().first < stamp_ns - kTipHistoryNs) recent_tips_.pop_front();
}

void ScanExecutiveComponent::on_operating_state(const crtk_msgs::msg::OperatingState& msg) {
  robot_state_ = msg.state();
  robot_ready_ = msg.state() == "ENABLED" && msg.is_homed() && !msg.is_busy();
  if (msg.state() == "FAULT" && state_ != "FAULT") {
    stop("FAULT", "the PSM is in FAULT (see /PSM1/error); clear it and re-enable and home the arm before scanning");
  }
}

void ScanExecutiveComponent::on_safety_stop(const endoscan_msgs::msg::SafetyStop& msg) {
  if (!msg.active() || state_ == "FAULT") return;
  const std::string source = msg.source().empty() ? "user" : msg.source();
  stop("STOPPED", "/safety/stop from " + source + ": " + msg.reason() + "; release it, then send a new request");
}

void ScanExecutiveComponent::on_servo_status(const crtk_msgs::msg::StringStamped& msg) {
  servo_status_ = msg.string();
  const bool holding = servo_status_.rfind("hold", 0) == 0;
  if (!holding) servo_hold_since_ns_ = -1;
  if (holding && servo_hold_since_ns_ < 0) servo_hold_since_ns_ = node_.now_ns();
}

// Coverage counts where the tip was when each valid frame was taken: "in contact" over a
// window would also count the stretch after contact was lost, until the window empties.
void ScanExecutiveComponent::on_shift(const endoscan_msgs::msg::MosaicShift& msg) {
  if (!msg.valid()) return;
  if (state_ == "LOCAL" && scan_.scanning) {
    if (const std::optional<Eigen::Vector3d> tip = tip_at(core::from_time_msg(msg.header().stamp()))) {
      scan_.contact_xy_m.emplace_back((scan_.T_camera_start.inverse() * *tip).head<2>());
    }
  }
  const std::int64_t now_ns = node_.now_ns();
  valid_shift_ns_.push_back(now_ns);
  while (!valid_shift_ns_.empty() && valid_shift_ns_.front() < now_ns - seconds_ns(options_.contact_window_s)) {
    valid_shift_ns_.pop_front();
  }
}

std::optional<Eigen::Vector3d> ScanExecutiveComponent::tip_at(std::int64_t stamp_ns) const {
  const auto nearest = std::min_element(recent_tips_.begin(), recent_tips_.end(), [stamp_ns](const auto& a, const auto& b) {
    return std::llabs(a.first - stamp_ns) < std::llabs(b.first - stamp_ns);
  });
  if (nearest == recent_tips_.end() || std::llabs(nearest->first - stamp_ns) > kTipMatchNs) return std::nullopt;
  return nearest->second;
}

bool ScanExecutiveComponent::in_contact() const {
  const std::int64_t since = node_.now_ns() - seconds_ns(options_.contact_window_s);
  const auto recent = std::count_if(valid_shift_ns_.begin(), valid_shift_ns_.end(),
                                    [since](std::int64_t t) { return t >= since; });
  return recent >= options_.contact_frames;
}

void ScanExecutiveComponent::tick() {
  if (state_ == "IDLE" || state_ == "RECONSTRUCTING") tick_startup();
  if (plan_.request_stamp_ns >= 0 && node_.now_ns() > plan_.deadline_ns) {
    plan_.request_stamp_ns = -1;
    scan_ = plan_.scan;
    stop("STOPPED", "region " + scan_.region_id + " not scanned: no answer from the trajectory_planner within " +
                        detail::fixed(options_.plan_timeout_s, 1) + " s; is it running?");
  }
  if (state_ == "GLOBAL") tick_global();
  if (state_ == "LOCAL") tick_local();
  if (state_ == "RETURNING") tick_returning();
  if (moving(state_)) check_servo_hold();
  publish_status();
}

void ScanExecutiveComponent::tick_startup() {
  if (!robot_ready_) {
    request_robot_ready();
    message_ = "waiting for the PSM to be ENABLED and homed (now " + (robot_state_.empty() ? "unknown" : robot_state_) + ")";
    return;
  }
  if (!standby_ && pose_) standby_ = *pose_;
  if (!standby_) {
    message_ = "waiting for /probe/pose (is the marker in view and pose_filter running?)";
    return;
  }
  if (!surface_ready_) {
    enter("RECONSTRUCTING", "waiting for /surface/points from stereo_reconstruction");
    return;
  }
  hold(*standby_);
  enter("STANDBY", "ready: send a scan request (endoscan scan --target-px U,V)");
}

// Once each: "enable" when DISABLED, "home" once ENABLED, as the dVRK console would.
void ScanExecutiveComponent::request_robot_ready() {
  if (!options_.enable_robot || robot_state_.empty()) return;
  if (robot_state_ == "DISABLED" && !enable_sent_) {
    send_state_command("enable");
    enable_sent_ = true;
  } else if (robot_state_ == "ENABLED" && !home_sent_) {
    send_state_command("home");
    home_sent_ = true;
  }
}

void ScanExecutiveComponent::tick_global() {
  double error_mm = 0.0;
  if (arrived(node_.now_ns(), &error_mm)) {
    start_contact();
  } else if (node_.now_ns() > path_.end_ns() + seconds_ns(options_.arrive_timeout_s)) {
    stop("STOPPED", "region " + scan_.region_id + ": start pose unreachable, the tip is still " +
                        detail::fixed(error_mm) + " mm from it " + detail::fixed(options_.arrive_timeout_s, 1) +
                        " s after the planned arrival");
  }
}

void ScanExecutiveComponent::tick_local() {
  const std::int64_t now_ns = node_.now_ns();
  if (!scan_.scanning) {
    if (in_contact()) {
      start_pattern();
    } else if (now_ns > scan_.deadline_ns) {
      stop("STOPPED", "region " + scan_.region_id + ": no pCLE contact within " +
                          detail::fixed(options_.contact_timeout_s, 1) +
                          " s of the start pose: the target may be off the tissue, or the surface far from its "
                          "reconstruction; check /mosaic/shift and the depth servo in /servo/status");
    }
    return;
  }
  update_coverage(false);
  if (path_.sample(now_ns).finished) {
    update_coverage(true);
    if (!start_gap_fill()) start_return(false);
  }
}

// Where contact was lost the pattern left gaps; the probe goes back to them on the tangent
// plane (views at the middle of each gap, nearest first) while the coverage counts on.
bool ScanExecutiveComponent::start_gap_fill() {
  if (scan_.gap_fill_passes >= options_.gap_fill_passes || scan_.contact_xy_m.empty() || path_.empty()) return false;
  const std::vector<Eigen::Vector2d> views = gap_views();
  if (views.empty()) return false;
  ++scan_.gap_fill_passes;
  const Eigen::Isometry3d here = path_.poses().back();
  std::vector<Eigen::Isometry3d> poses{here};
  const Eigen::Vector2d here_xy = (scan_.T_camera_start.inverse() * here.translation()).head<2>();
  for (const Eigen::Vector2d& v : nearest_first(here_xy, views)) {
    poses.push_back(scan_.T_camera_start * Eigen::Translation3d(v.x(), v.y(), 0.0));
  }
  if (!follow(poses, scan_.speed_mm_s, options_.gap_view_dwell_s)) return true;  // follow() stopped the scan (FAULT)
  enter("LOCAL", "region " + scan_.region_id + ": coverage " + detail::fixed(100.0 * scan_.coverage, 1) +
                     " %, back to " + std::to_string(views.size()) + " gap views (revisit " +
                     std::to_string(scan_.gap_fill_passes) + " of " + std::to_string(options_.gap_fill_passes) + ")");
  return true;
}

// The gaps' views on the start plane (m), none when covered or when they cannot be planned.
std::vector<Eigen::Vector2d> ScanExecutiveComponent::gap_views() const {
  std::vector<Eigen::Vector2d> views;
  CoverageOptions shrunk = coverage_options();
  shrunk.fov_um -= 2.0 * options_.gap_margin_um;
  if (core::Status s = plan_gap_views(scan_.contact_xy_m, region_shape(), scan_.width_mm, shrunk,
                                      options_.gap_view_radius_um, options_.gap_fill_max_views, &views);
      !s) {
    node_.log().warn("region {}: no revisit of the gaps: {}", scan_.region_id, s.message());
    views.clear();
  }
  return views;
}

void ScanExecutiveComponent::tick_returning() {
  double error_mm = 0.0;
  const bool there = arrived(node_.now_ns(), &error_mm);
  if (!there && node_.now_ns() <= path_.end_ns() + seconds_ns(options_.arrive_timeout_s)) return;
  if (!there) node_.log().warn("back at standby only within {} mm", detail::fixed(error_mm));
  outbound_.clear();
  if (scan_.aborting) {
    stop("STOPPED", "region " + scan_.region_id + " aborted by request; back at standby; coverage " +
                        detail::fixed(100.0 * scan_.coverage, 1) + " %");
    hold(*standby_);
    return;
  }
  finish_region();
}

void ScanExecutiveComponent::check_servo_hold() {
  if (servo_hold_since_ns_ < 0) return;
  const double held_s = static_cast<double>(node_.now_ns() - servo_hold_since_ns_) / kNsPerS;
  if (held_s < options_.hold_timeout_s) return;
  const bool tracking = servo_status_.find("tracking") != std::string::npos || servo_status_.find("pose") != std::string::npos;
  stop("STOPPED", std::string(tracking ? "tracking lost" : "servo held") + " for " + detail::fixed(held_s, 1) +
                      " s in " + state_ + " of region " + scan_.region_id + " (" + servo_status_ +
                      "); the mosaic so far is kept");
}

void ScanExecutiveComponent::start_contact() {
  scan_.scanning = false;
  scan_.deadline_ns = node_.now_ns() + seconds_ns(options_.contact_timeout_s);
  hold(scan_.T_camera_start);
  enter("LOCAL", "seeking contact at the start of region " + scan_.region_id);
}

void ScanExecutiveComponent::start_pattern() {
  scan_.scanning = true;
  if (follow(plan_.local, scan_.speed_mm_s)) {
    enter("LOCAL", std::string(scan_.raster ? "raster" : "spiral") + " scan of region " + scan_.region_id);
  }
}

void ScanExecutiveComponent::start_return(bool aborting) {
  scan_.aborting = aborting;
  if (!standby_) {
    stop("STOPPED", "region " + scan_.region_id + " stopped: no standby pose to return to");
    return;
  }
  const Eigen::Isometry3d here = pose_ ? *pose_ : path_.sample(node_.now_ns()).pose;
  if (follow(way_back(here), options_.global_speed_mm_s)) {
    enter("RETURNING", std::string(aborting ? "aborted: " : "") + "back to standby from region " + scan_.region_id);
  }
}

// Lift off, then back along the way out from its waypoint nearest the probe. One slerp
// straight to standby would not do: the marker-facing start pose is about half a turn about
// the probe axis from the standby pose, a slerp then may turn the other way round, and the
// arm's roll joint winds on past its limit (the PSM faults).
std::vector<Eigen::Isometry3d> ScanExecutiveComponent::way_back(const Eigen::Isometry3d& here) const {
  std::vector<Eigen::Isometry3d> poses{here, along_axis(here, -options_.retract_mm)};
  if (const std::optional<std::size_t> nearest = nearest_pose(outbound_, poses.back())) {
    for (std::size_t i = *nearest + 1; i-- > 0;) poses.push_back(outbound_[i]);
  }
  poses.push_back(*standby_);
  return poses;
}

void ScanExecutiveComponent::finish_region() {
  ++regions_done_;
  hold(*standby_);
  enter("DONE", "region " + scan_.region_id + " scanned: coverage " + detail::fixed(100.0 * scan_.coverage, 1) +
                    " %; back at standby, ready for the next region");
}

bool ScanExecutiveComponent::follow(const std::vector<Eigen::Isometry3d>& poses, double speed_mm_s,
                                    double dwell_s) {
  WaypointFollower follower;
  WaypointFollowerOptions options;
  options.speed_mm_s = speed_mm_s;
  options.angular_speed_deg_s = options_.angular_speed_deg_s;
  std::vector<double> arrivals;
  std::vector<Eigen::Isometry3d> timed;
  core::Status s = follower.set_path(poses, options);
  for (int i = 0; s && i < follower.waypoint_count(); ++i) {
    // A dwell is the same pose twice, dwell_s apart; the dwells before it delay each arrival.
    const double arrival_s = follower.arrival_s(i) + dwell_s * std::max(0, i - 1);
    const int copies = (i > 0 && dwell_s > 0.0) ? 2 : 1;
    for (int c = 0; c < copies; ++c) {
      arrivals.push_back(arrival_s + c * dwell_s);
      timed.push_back(poses[static_cast<std::size_t>(i)]);
    }
  }
  if (s) s = path_.set(TimedPath::stamps_from_arrivals(node_.now_ns() + kPathLeadNs, arrivals), timed);
  if (!s) {
    stop("FAULT", "could not time the trajectory: " + s.message());
    return false;
  }
  publish_path();
  return true;
}

void ScanExecutiveComponent::publish_path() {
  nav_msgs::msg::Path msg;
  msg.header().frame_id("camera");
  msg.header().stamp(core::to_time_msg(node_.now_ns()));
  for (int i = 0; i < path_.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    msg.poses().push_back(geometry::to_pose_stamped(path_.poses()[k], path_.stamps_ns()[k], "camera"));
  }
  path_pub_->publish(msg);
}

void ScanExecutiveComponent::hold(const Eigen::Isometry3d& pose) { follow({pose}, options_.global_speed_mm_s); }

// An empty path: the servo sends nothing and the PSM keeps its last setpoint.
void ScanExecutiveComponent::hold_here() {
  path_.clear();
  nav_msgs::msg::Path msg;
  msg.header().frame_id("camera");
  msg.header().stamp(core::to_time_msg(node_.now_ns()));
  path_pub_->publish(msg);
}

bool ScanExecutiveComponent::arrived(std::int64_t now_ns, double* error_mm) const {
  if (path_.empty() || !pose_) return false;
  *error_mm = kMmPerM * (pose_->translation() - path_.poses().back().translation()).norm();
  return now_ns >= path_.end_ns() && *error_mm <= options_.arrive_tolerance_mm;
}

void ScanExecutiveComponent::update_coverage(bool force) {
  const std::int64_t now_ns = node_.now_ns();
  if (!force && now_ns - scan_.last_coverage_ns < seconds_ns(options_.coverage_period_s)) return;
  scan_.last_coverage_ns = now_ns;
  if (scan_.contact_xy_m.empty()) return;
  CoverageResult result;
  if (compute_coverage(scan_.contact_xy_m, region_shape(), scan_.width_mm, coverage_options(), &result)) {
    scan_.coverage = result.covered_fraction;
  }
}

CoverageOptions ScanExecutiveComponent::coverage_options() const {
  CoverageOptions options;
  options.fov_um = options_.fov_um;
  options.cell_um = 10.0;
  return options;
}

RegionShape ScanExecutiveComponent::region_shape() const {
  return scan_.raster ? RegionShape::kSquare : RegionShape::kDisc;
}

void ScanExecutiveComponent::enter(const std::string& state, const std::string& message) {
  const bool changed = state != state_ || message != message_;
  state_ = state;
  message_ = message;
  if (changed) {
    node_.log().info("{}: {}", state_, message_);
    publish_status();
  }
}

void ScanExecutiveComponent::stop(const std::string& state, const std::string& message) {
  if (state == "FAULT") outbound_.clear();  // the arm is re-homed after a fault: the way out is gone
  hold_here();
  servo_hold_since_ns_ = -1;
  node_.log().warn("{}: {}", state, message);
  enter(state, message);
}

void ScanExecutiveComponent::publish_status() {
  endoscan_msgs::msg::ScanStatus msg;
  const std::int64_t now_ns = node_.now_ns();
  msg.header().stamp(core::to_time_msg(now_ns));
  msg.state(state_);
  msg.region_id(scan_.region_id);
  if (moving(state_) && !path_.empty()) {
    const TimedSample at = path_.sample(now_ns);
    msg.waypoint_index(static_cast<std::uint32_t>(at.waypoint_index));
    msg.waypoint_count(static_cast<std::uint32_t>(at.waypoint_count));
    msg.progress_fraction(at.progress_fraction);
  }
  msg.coverage_fraction(scan_.coverage);
  msg.in_contact(in_contact());
  msg.message(message_);
  status_pub_->publish(msg);
}

void ScanExecutiveComponent::send_state_command(const std::string& command) {
  crtk_msgs::msg::StringStamped msg;
  msg.header().stamp(core::to_time_msg(node_.now_ns()));
  msg.string(command);
  state_command_pub_->publish(msg);
  node_.log().info("PSM: {}", command);
}

}  // namespace endoscan::scan
