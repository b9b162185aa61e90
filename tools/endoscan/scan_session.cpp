#include "scan_session.hpp"

#include "endoscan/geometry/pose_msgs.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <thread>

namespace endoscan::cli {
namespace {

using Q = core::QosProfile;
namespace Request = endoscan_msgs::msg::ScanRequest_Constants;

std::vector<Eigen::Isometry3d> poses_of(const nav_msgs::msg::Path& msg) {
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& stamped : msg.poses()) {
    Eigen::Isometry3d pose;
    if (geometry::from_pose_msg(stamped.pose(), &pose)) poses.push_back(pose);
  }
  return poses;
}

}  // namespace

ScanSession::ScanSession(const ScanArgs& args) : args_(args) { record_.region_id = args.region_id; }

ScanSession::~ScanSession() {
  if (node_) node_->stop();
  subscriptions_.clear();
  request_pub_.reset();
  node_.reset();
  context_.reset();
}

ScanRecord ScanSession::record() {
  std::lock_guard<std::mutex> lock(mutex_);
  return record_;
}

core::Status ScanSession::open() {
  core::ContextOptions options;
  options.participant_name = "endoscan_scan";
  core::Status s = core::ContextOptions::from_environment(&options);
  if (s) s = core::Context::create(options, &context_);
  if (!s) return s;
  node_ = std::make_unique<core::Node>(*context_, "endoscan_scan", core::Params());
  request_pub_ = node_->create_publisher<endoscan_msgs::msg::ScanRequest>("/scan/request", Q::default_profile());
  subscribe();
  node_->start();
  return core::Status::ok();
}

void ScanSession::subscribe() {
  core::Node& n = *node_;
  auto add = [this](auto subscription) { subscriptions_.push_back(subscription); };
  add(n.create_subscription<endoscan_msgs::msg::ScanStatus>(
      "/scan/status", Q::default_profile(), [this](const endoscan_msgs::msg::ScanStatus& m) { on_status(m); }));
  if (!args_.record) return;
  add(n.create_subscription<nav_msgs::msg::Path>("/scan/global_trajectory", Q::latched(), [this](const nav_msgs::msg::Path& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    record_.planned_global = poses_of(m);
  }));
  add(n.create_subscription<nav_msgs::msg::Path>("/scan/trajectory", Q::latched(), [this](const nav_msgs::msg::Path& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    record_.planned_local = poses_of(m);
  }));
  add(n.create_subscription<nav_msgs::msg::Path>("/servo/path", Q::latched(),
                                                  [this](const nav_msgs::msg::Path& m) { on_servo_path(m); }));
  auto tip_log = [this](std::vector<StampedTip> ScanRecord::*member) {
    return [this, member](std::int64_t stamp_ns, const geometry_msgs::msg::Pose& pose_msg) {
      Eigen::Isometry3d pose;
      if (!geometry::from_pose_msg(pose_msg, &pose)) return;
      std::lock_guard<std::mutex> lock(mutex_);
      if (started_ && !finished_) (record_.*member).push_back({stamp_ns, pose});
    };
  };
  add(n.create_subscription<geometry_msgs::msg::PoseWithCovarianceStamped>(
      "/probe/pose", Q::default_profile(),
      [log = tip_log(&ScanRecord::filtered)](const geometry_msgs::msg::PoseWithCovarianceStamped& m) {
        log(core::from_time_msg(m.header().stamp()), m.pose().pose());
      }));
  add(n.create_subscription<geometry_msgs::msg::PoseStamped>(
      "/probe/camera_pose", Q::sensor_data(),
      [log = tip_log(&ScanRecord::camera)](const geometry_msgs::msg::PoseStamped& m) {
        log(core::from_time_msg(m.header().stamp()), m.pose());
      }));
  add(n.create_subscription<endoscan_msgs::msg::MosaicShift>(
      "/mosaic/shift", Q::default_profile().with_depth(100), [this](const endoscan_msgs::msg::MosaicShift& m) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!started_ || finished_ || m.region_id() != args_.region_id) return;
        record_.shifts.push_back({core::from_time_msg(m.header().stamp()), m.dx_um(), m.dy_um(), m.x_um(), m.y_um(),
                                  m.valid(), m.ncc()});
      }));
  // Ground truth, for the accuracy summary only; present only when the simulator runs.
  add(n.create_subscription<geometry_msgs::msg::PoseStamped>(
      "/sim/truth/probe_tip", Q::default_profile(), [log = tip_log(&ScanRecord::truth)](const geometry_msgs::msg::PoseStamped& m) {
        log(core::from_time_msg(m.header().stamp()), m.pose());
      }));
}

// The local pattern is the one /servo/path with as many poses as the planned local trajectory.
void ScanSession::on_servo_path(const nav_msgs::msg::Path& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (msg.poses().size() < 2 || msg.poses().size() != record_.planned_local.size()) return;
  std::vector<std::int64_t> stamps;
  for (const auto& p : msg.poses()) stamps.push_back(core::from_time_msg(p.header().stamp()));
  if (!record_.local_path.set(stamps, poses_of(msg))) record_.local_path.clear();
}

// The executive is not the request's only reader: the planner and the mosaicker must have
// matched too, or the request reaches the executive but no plan comes (or no new mosaic
// region). Discovery has settled once the reader count has not changed for 0.5 s (at most 3 s).
void ScanSession::wait_for_subscribers_to_settle() const {
  const auto start = std::chrono::steady_clock::now();
  auto changed = start;
  std::size_t count = request_pub_->matched_count();
  while (std::chrono::steady_clock::now() - changed < std::chrono::milliseconds(500) &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(3)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::size_t now_count = request_pub_->matched_count();
    if (now_count != count) changed = std::chrono::steady_clock::now();
    count = now_count;
  }
}

// Waits until the executive can take a request (STANDBY, DONE or STOPPED): at start-up it
// first homes the arm and waits for the surface.
core::Status ScanSession::send_request() {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(args_.ready_timeout_s);
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (ready_ && request_pub_->matched_count() > 0) break;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      std::lock_guard<std::mutex> lock(mutex_);
      return core::Status::error(last_state_.empty()
                                     ? "no /scan/status from a scan_executive: is the launch running on this ROS_DOMAIN_ID?"
                                     : "the scan executive is still " + last_state_ + " (" + last_message_ +
                                           "); see its log");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  wait_for_subscribers_to_settle();
  endoscan_msgs::msg::ScanRequest msg;
  msg.header().stamp(core::to_time_msg(core::Clock().now_ns()));
  msg.header().frame_id("camera");
  msg.region_id(args_.region_id);
  msg.command(Request::COMMAND_START);
  msg.pattern(args_.pattern == "raster" ? Request::PATTERN_RASTER : Request::PATTERN_SPIRAL);
  msg.width_mm(args_.width_mm);
  msg.speed_mm_s(args_.speed_mm_s);
  if (!args_.target_px.empty()) {
    msg.target_mode(Request::TARGET_PIXEL);
    msg.target_u_px(args_.target_px[0]);
    msg.target_v_px(args_.target_px[1]);
  } else {
    msg.target_mode(Request::TARGET_POINT);
    msg.target_point().x(args_.target_m[0]);
    msg.target_point().y(args_.target_m[1]);
    msg.target_point().z(args_.target_m[2]);
  }
  request_pub_->publish(msg);
  return core::Status::ok();
}

void ScanSession::on_status(const endoscan_msgs::msg::ScanStatus& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool ours = msg.region_id() == args_.region_id;
  const std::string& state = msg.state();
  ready_ = state == "STANDBY" || state == "DONE" || state == "STOPPED";
  last_message_ = msg.message();
  if (ours && (state == "GLOBAL" || state == "LOCAL" || state == "RETURNING")) started_ = true;
  const bool end = state == "DONE" || state == "STOPPED" || state == "FAULT";
  if (ours && end && (started_ || state != "DONE") && !finished_) {
    finished_ = msg;
    record_.coverage_fraction = msg.coverage_fraction();
    record_.final_state = state;
    record_.final_message = msg.message();
  }
  if (ours) print_progress(msg, state != last_state_);
  last_state_ = state;
}

void ScanSession::print_progress(const endoscan_msgs::msg::ScanStatus& s, bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_print_ < std::chrono::milliseconds(tty_ ? 200 : 5000)) return;
  last_print_ = now;
  constexpr int kBar = 30;
  const int filled = static_cast<int>(std::lround(s.progress_fraction() * kBar));
  const std::string bar = std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(kBar - filled), '.');
  std::fprintf(stderr, "%s[%s] %-9s wp %u/%u coverage %5.1f%% %s  %s%s", tty_ ? "\r" : "", bar.c_str(), s.state().c_str(),
               s.waypoint_index(), s.waypoint_count(), 100.0 * s.coverage_fraction(), s.in_contact() ? "contact" : "       ",
               s.message().substr(0, 60).c_str(), tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
}

int ScanSession::follow() {
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + std::chrono::duration<double>(args_.timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (finished_) {
        record_.duration_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::fprintf(stderr, "%s%s: %s\n", tty_ ? "\n" : "", finished_->state().c_str(), finished_->message().c_str());
        return finished_->state() == "DONE" ? 0 : 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::fprintf(stderr, "\nerror: region %s not finished after %.0f s (last state %s)\n", args_.region_id.c_str(),
               args_.timeout_s, last_state_.c_str());
  return 2;
}

}  // namespace endoscan::cli
