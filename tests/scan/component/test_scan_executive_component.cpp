// The scan_executive component in-process on a real Node, in a fake world over DDS: an ideal
// servo (the probe is wherever /servo/path says, now), a planner answering each request with
// a real global path and spiral, an arm that is ENABLED and homed, and a pCLE that is in
// contact while the probe is down. The whole sequence STANDBY -> GLOBAL -> LOCAL ->
// RETURNING -> DONE must run with full coverage, and each fault must stop it with a status
// that says why: a plan error, /safety/stop, the PSM in FAULT, tracking lost (the servo
// holding), no contact, an unreachable start pose.
#include "child_process.hpp"
#include "scan_executive_component.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/scan/local_trajectory.hpp"
#include "endoscan/scan/timed_path.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace {

using endoscan::test::wait_until;
using Q = endoscan::core::QosProfile;
namespace core = endoscan::core;
namespace geometry = endoscan::geometry;
namespace scan = endoscan::scan;
namespace Request = endoscan_msgs::msg::ScanRequest_Constants;
using ScanStatus = endoscan_msgs::msg::ScanStatus;
constexpr double kWaitS = 20.0;

Eigen::Isometry3d standby_pose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.0, 0.0, 0.05);
  return pose;
}

/// The scan's start, turned `roll_deg` about the probe axis from standby.
Eigen::Isometry3d start_pose(double roll_deg = 0.0) {
  Eigen::Isometry3d pose = standby_pose();
  pose.translation() += Eigen::Vector3d(0.004, 0.0, 0.02);
  pose.rotate(Eigen::AngleAxisd(roll_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  return pose;
}

/// Rotation about the probe axis from standby, deg in (-180, 180].
double roll_deg(const Eigen::Isometry3d& pose) {
  return std::atan2(pose.linear()(1, 0), pose.linear()(0, 0)) * 180.0 / M_PI;
}

nav_msgs::msg::Path path_msg(const std::vector<Eigen::Isometry3d>& poses, std::int64_t stamp_ns) {
  nav_msgs::msg::Path msg;
  msg.header().frame_id("camera");
  msg.header().stamp(core::to_time_msg(stamp_ns));
  for (const auto& pose : poses) msg.poses().push_back(geometry::to_pose_stamped(pose, 0, "camera"));
  return msg;
}

/// What the fake world injects.
struct Faults {
  std::atomic<bool> plan_error{false};
  std::atomic<bool> no_contact{false};
  std::atomic<bool> frozen{false};  ///< the probe stops following (unreachable)
  std::atomic<bool> servo_holding{false};
  /// The planner turns the probe 190 deg about its axis on the way out, in 10 deg steps: a
  /// slerp straight back would turn the other way round.
  std::atomic<bool> long_turn{false};
  /// The pCLE sees nothing while the tip is in this patch of the start plane during the
  /// pattern (contact lost there, found again later).
  std::atomic<bool> lost_patch{false};
};

/// Where contact is lost under faults_.lost_patch: 0.3 x 0.34 mm beside the spiral's centre,
/// wide enough that the views around it leave its middle unseen (150 um from its border).
bool in_lost_patch(const Eigen::Isometry3d& probe) {
  const Eigen::Vector3d p = start_pose().inverse() * probe.translation();
  return p.x() > 0.02e-3 && p.x() < 0.32e-3 && std::abs(p.y()) < 0.17e-3;
}

class ScanExecutiveComponent : public ::testing::Test {
 protected:
  void SetUp() override {
    core::ContextOptions options;
    options.domain_id = endoscan::test::random_domain_id();
    options.transport.localhost_only = true;
    ASSERT_TRUE(core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<core::Node>(*context_, "executive_test", core::Params());
    create_endpoints();
    node_->start();
  }
  void TearDown() override {
    running_ = false;
    if (world_.joinable()) world_.join();
    if (exec_node_) exec_node_->stop();
    component_.reset();
    exec_node_.reset();
    if (node_) node_->stop();
  }

  void create_endpoints() {
    pose_pub_ = node_->create_publisher<geometry_msgs::msg::PoseWithCovarianceStamped>("/probe/pose", Q::default_profile());
    state_pub_ = node_->create_publisher<crtk_msgs::msg::OperatingState>("/PSM1/operating_state", Q::latched());
    surface_pub_ = node_->create_publisher<sensor_msgs::msg::PointCloud2>("/surface/points", Q::latched());
    request_pub_ = node_->create_publisher<endoscan_msgs::msg::ScanRequest>("/scan/request", Q::default_profile());
    global_pub_ = node_->create_publisher<nav_msgs::msg::Path>("/scan/global_trajectory", Q::latched());
    local_pub_ = node_->create_publisher<nav_msgs::msg::Path>("/scan/trajectory", Q::latched());
    result_pub_ = node_->create_publisher<crtk_msgs::msg::StringStamped>("/scan/plan_result", Q::default_profile());
    stop_pub_ = node_->create_publisher<endoscan_msgs::msg::SafetyStop>("/safety/stop", Q::latched());
    shift_pub_ = node_->create_publisher<endoscan_msgs::msg::MosaicShift>("/mosaic/shift", Q::default_profile());
    servo_status_pub_ = node_->create_publisher<crtk_msgs::msg::StringStamped>("/servo/status", Q::default_profile());
    path_sub_ = node_->create_subscription<nav_msgs::msg::Path>("/servo/path", Q::latched(), [this](const nav_msgs::msg::Path& m) {
      std::vector<std::int64_t> stamps;
      std::vector<Eigen::Isometry3d> poses;
      for (const auto& p : m.poses()) {
        Eigen::Isometry3d pose;
        ASSERT_TRUE(geometry::from_pose_msg(p.pose(), &pose));
        stamps.push_back(core::from_time_msg(p.header().stamp()));
        poses.push_back(pose);
      }
      std::lock_guard<std::mutex> lock(mutex_);
      paths_.emplace_back(status_.state(), poses);
      path_stamps_.push_back(stamps);
      if (status_.state() == "LOCAL" && poses.size() > 1) ++local_paths_;
      if (poses.empty()) {
        path_.clear();
      } else {
        ASSERT_TRUE(path_.set(stamps, poses));
      }
    });
    status_sub_ = node_->create_subscription<ScanStatus>("/scan/status", Q::default_profile(), [this](const ScanStatus& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (states_.empty() || states_.back() != m.state()) states_.push_back(m.state());
      status_ = m;
    });
    request_sub_ = node_->create_subscription<endoscan_msgs::msg::ScanRequest>(
        "/scan/request", Q::default_profile(), [this](const endoscan_msgs::msg::ScanRequest& m) { plan(m); });
  }

  // The planner's answer: the global path from standby and a 0.6 mm spiral at the start pose.
  void plan(const endoscan_msgs::msg::ScanRequest& m) {
    if (m.command() != Request::COMMAND_START) return;
    const std::int64_t stamp_ns = core::from_time_msg(m.header().stamp());
    crtk_msgs::msg::StringStamped result;
    result.header().stamp(m.header().stamp());
    if (faults_.plan_error) {
      global_pub_->publish(path_msg({}, stamp_ns));
      local_pub_->publish(path_msg({}, stamp_ns));
      result.string("error: target (1.00, 2.00) px is off the surface");
      result_pub_->publish(result);
      return;
    }
    const double turn_deg = faults_.long_turn ? 190.0 : 0.0;
    scan::LocalTrajectoryOptions options;
    options.width_mm = 0.6;
    std::vector<scan::Waypoint> spiral;
    ASSERT_TRUE(scan::plan_local_trajectory(start_pose(turn_deg), options, &spiral));
    std::vector<Eigen::Isometry3d> local;
    local.reserve(spiral.size());
    for (const auto& w : spiral) local.push_back(w.pose);
    std::vector<Eigen::Isometry3d> global{standby_pose()};
    for (int deg = 10; deg < static_cast<int>(turn_deg); deg += 10) {
      global.push_back(standby_pose().rotate(Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ())));
    }
    Eigen::Isometry3d hover = start_pose(turn_deg);
    hover.translation().z() -= 0.005;
    global.push_back(hover);
    global.push_back(start_pose(turn_deg));
    global_pub_->publish(path_msg(global, stamp_ns));
    local_pub_->publish(path_msg(local, stamp_ns));
    result.string("ok: " + std::to_string(global.size()) + " global + " + std::to_string(local.size()) + " local waypoints");
    result_pub_->publish(result);
  }

  void start_executive(const std::vector<std::pair<std::string, std::string>>& values = {}) {
    core::Params params("scan_executive", {});
    params.set("local_speed_mm_s", "3.0", "test");
    params.set("global_speed_mm_s", "20.0", "test");
    params.set("contact_timeout_s", "1.5", "test");
    params.set("hold_timeout_s", "0.5", "test");
    params.set("arrive_timeout_s", "1.5", "test");
    params.set("status_rate_hz", "20.0", "test");
    for (const auto& [key, value] : values) params.set(key, value, "test");
    exec_node_ = std::make_unique<core::Node>(*context_, "scan_executive", params);
    component_ = std::make_unique<scan::ScanExecutiveComponent>(*exec_node_, exec_node_->params());
    exec_node_->params().check_all_declared();
    exec_node_->start();
    ASSERT_TRUE(wait_until([&] { return request_pub_->matched_count() > 1 && pose_pub_->matched_count() > 0 &&
                                        path_sub_->matched_count() > 0 && status_sub_->matched_count() > 0; },
                           kWaitS));
    crtk_msgs::msg::OperatingState state;
    state.state("ENABLED");
    state.is_homed(true);
    state_pub_->publish(state);
    sensor_msgs::msg::PointCloud2 cloud;
    cloud.width(1);
    cloud.height(1);
    surface_pub_->publish(cloud);
    world_ = std::thread([this] { run_world(); });
    ASSERT_TRUE(wait_for_state("STANDBY"));
  }

  // 100 Hz: the probe where the path says (unless frozen), shifts while it is down, the servo's status.
  void run_world() {
    Eigen::Isometry3d probe = standby_pose();
    std::uint64_t frame = 0;
    while (running_) {
      const std::int64_t now_ns = core::Clock().now_ns();
      bool local = false;
      bool in_pattern = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!path_.empty() && !faults_.frozen) probe = path_.sample(now_ns).pose;
        local = status_.state() == "LOCAL";
        in_pattern = local_paths_ < 2;
      }
      pose_pub_->publish(geometry::to_pose_with_covariance_stamped(probe, geometry::Covariance6d::Identity() * 1e-10,
                                                                   now_ns, "camera"));
      const bool lost = faults_.no_contact || (faults_.lost_patch && in_pattern && in_lost_patch(probe));
      publish_shift(local && !lost, now_ns, ++frame);
      crtk_msgs::msg::StringStamped servo;
      servo.header().stamp(core::to_time_msg(now_ns));
      servo.string(faults_.servo_holding ? "hold: tracking_lost (marker not tracked for 250 ms)" : "pass");
      servo_status_pub_->publish(servo);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  void publish_shift(bool valid, std::int64_t now_ns, std::uint64_t frame) {
    endoscan_msgs::msg::MosaicShift shift;
    shift.header().stamp(core::to_time_msg(now_ns));
    shift.frame_sequence(frame);
    shift.valid(valid);
    shift_pub_->publish(shift);
  }

  void request(const std::string& region) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      requested_ = region;
    }
    endoscan_msgs::msg::ScanRequest msg;
    msg.header().stamp(core::to_time_msg(core::Clock().now_ns()));
    msg.region_id(region);
    msg.command(Request::COMMAND_START);
    msg.pattern(Request::PATTERN_SPIRAL);
    msg.width_mm(0.6);
    msg.target_mode(Request::TARGET_PIXEL);
    request_pub_->publish(msg);
  }
  /// The state, of the region last requested (any region before the first request).
  bool wait_for_state(const std::string& state, double timeout_s = kWaitS) {
    return wait_until([&] {
      std::lock_guard<std::mutex> lock(mutex_);
      return status_.state() == state && (requested_.empty() || status_.region_id() == requested_);
    }, timeout_s);
  }
  ScanStatus status() {
    std::lock_guard<std::mutex> lock(mutex_);
    return status_;
  }
  std::vector<std::string> states() {
    std::lock_guard<std::mutex> lock(mutex_);
    return states_;
  }
  void publish_stop() {
    endoscan_msgs::msg::SafetyStop stop;
    stop.active(true);
    stop.source("test");
    stop.reason("foot pedal");
    stop_pub_->publish(stop);
  }

  Faults faults_;
  std::atomic<bool> running_{true};
  std::thread world_;
  std::mutex mutex_;
  scan::TimedPath path_;
  std::vector<std::pair<std::string, std::vector<Eigen::Isometry3d>>> paths_;  ///< state when received, poses
  std::vector<std::vector<std::int64_t>> path_stamps_;  ///< the stamps of each of paths_ (ns)
  int local_paths_ = 0;  ///< paths of more than one pose received in LOCAL: the pattern, then revisits
  ScanStatus status_;
  std::vector<std::string> states_;
  std::string requested_;
  std::unique_ptr<core::Context> context_;
  std::unique_ptr<core::Node> node_;
  std::unique_ptr<core::Node> exec_node_;
  std::unique_ptr<scan::ScanExecutiveComponent> component_;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseWithCovarianceStamped>> pose_pub_;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::OperatingState>> state_pub_;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::PointCloud2>> surface_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::ScanRequest>> request_pub_;
  std::shared_ptr<core::Publisher<nav_msgs::msg::Path>> global_pub_, local_pub_;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::StringStamped>> result_pub_, servo_status_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::SafetyStop>> stop_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::MosaicShift>> shift_pub_;
  std::shared_ptr<core::Subscription<nav_msgs::msg::Path>> path_sub_;
  std::shared_ptr<core::Subscription<ScanStatus>> status_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::ScanRequest>> request_sub_;
};

TEST_F(ScanExecutiveComponent, RunsTheWholeSequenceWithFullCoverageTwice) {
  start_executive();
  for (const std::string region : {"r1", "r2"}) {
    request(region);
    ASSERT_TRUE(wait_for_state("DONE", 30.0)) << status().state() << ": " << status().message();
    EXPECT_EQ(status().region_id(), region);
    EXPECT_GE(status().coverage_fraction(), 0.99) << status().message();
    EXPECT_NE(status().message().find("coverage"), std::string::npos);
  }
  const std::vector<std::string> expected = {"STANDBY", "GLOBAL", "LOCAL", "RETURNING", "DONE",
                                             "GLOBAL", "LOCAL", "RETURNING", "DONE"};
  std::vector<std::string> seen = states();
  seen.erase(seen.begin(), std::find(seen.begin(), seen.end(), "STANDBY"));
  EXPECT_EQ(seen, expected);
}

// Contact lost over a patch of the spiral: after the pattern the probe goes back there (a
// path in LOCAL after the spiral's, ending in the patch's surroundings) and the region is
// covered after all. Without the revisit the patch stays a gap.
TEST_F(ScanExecutiveComponent, GoesBackToWhereContactWasLost) {
  faults_.lost_patch = true;
  start_executive();
  request("r1");
  ASSERT_TRUE(wait_for_state("DONE", 30.0)) << status().state() << ": " << status().message();
  EXPECT_GE(status().coverage_fraction(), 0.99) << status().message();
  std::vector<std::vector<Eigen::Isometry3d>> local_paths;
  std::vector<std::vector<std::int64_t>> local_stamps;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = 0; i < paths_.size(); ++i) {
      if (paths_[i].first != "LOCAL" || paths_[i].second.size() <= 1) continue;
      local_paths.push_back(paths_[i].second);
      local_stamps.push_back(path_stamps_[i]);
    }
  }
  ASSERT_GE(local_paths.size(), 2U) << "no revisit after the spiral";
  bool near_patch = false;
  for (const Eigen::Isometry3d& pose : local_paths[1]) {
    near_patch |= in_lost_patch(pose);
    EXPECT_NEAR((start_pose().inverse() * pose.translation()).z(), 0.0, 1e-9);  // on the tangent plane, as the pattern
  }
  EXPECT_TRUE(near_patch);
  // Each view after the start is held gap_view_dwell_s (0.3 s): the same pose twice.
  const std::vector<Eigen::Isometry3d>& revisit = local_paths[1];
  ASSERT_EQ(revisit.size() % 2, 1U) << "the start, then each view twice";
  for (std::size_t i = 1; i + 1 < revisit.size(); i += 2) {
    EXPECT_TRUE(revisit[i].isApprox(revisit[i + 1])) << "view " << i / 2 << " is not held";
    EXPECT_NEAR(1e-9 * static_cast<double>(local_stamps[1][i + 1] - local_stamps[1][i]), 0.3, 1e-6);
  }
}

TEST_F(ScanExecutiveComponent, WithoutTheRevisitTheLostPatchStaysAGap) {
  faults_.lost_patch = true;
  start_executive({{"gap_fill_passes", "0"}});
  request("r1");
  ASSERT_TRUE(wait_for_state("DONE", 30.0)) << status().state() << ": " << status().message();
  EXPECT_LT(status().coverage_fraction(), 0.99) << status().message();
}

// The arm's roll joint turns less than two full turns: coming back the other way round from a
// start pose half a turn from standby would wind it past its limit (the PSM faults).
TEST_F(ScanExecutiveComponent, ComesBackTheWayItWentOut) {
  faults_.long_turn = true;
  start_executive({{"angular_speed_deg_s", "90.0"}});
  request("r1");
  ASSERT_TRUE(wait_for_state("DONE", 30.0)) << status().message();
  std::vector<Eigen::Isometry3d> back;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& sent : paths_) {
      if (sent.second.size() > 1) back = sent.second;  // the newest path, not a hold
    }
  }
  ASSERT_GE(back.size(), 20U) << "the way back does not retrace the 20 waypoints out";
  EXPECT_NEAR(roll_deg(back.front()), -170.0, 1.0);  // 190 deg, as atan2 gives it
  EXPECT_NEAR(roll_deg(back.back()), 0.0, 1e-6);
  for (std::size_t i = 1; i < back.size(); ++i) {
    const double step_deg =
        Eigen::AngleAxisd(back[i - 1].linear().transpose() * back[i].linear()).angle() * 180.0 / M_PI;
    EXPECT_LT(step_deg, 30.0) << "waypoint " << i << ": a step this large may slerp the other way round";
  }
  double unwound_deg = 190.0;  // the roll, unwrapped, from the scan back to standby
  for (std::size_t i = 1; i < back.size(); ++i) {
    const double step = std::remainder(roll_deg(back[i]) - roll_deg(back[i - 1]), 360.0);
    unwound_deg += step;
    EXPECT_LE(step, 1e-6) << "waypoint " << i << " turns the roll on, not back";
  }
  EXPECT_NEAR(unwound_deg, 0.0, 1e-6) << "the roll comes back the other way round";
}

TEST_F(ScanExecutiveComponent, APlanErrorStopsWithThePlannersReason) {
  start_executive();
  faults_.plan_error = true;
  request("r1");
  ASSERT_TRUE(wait_for_state("STOPPED"));
  EXPECT_NE(status().message().find("off the surface"), std::string::npos) << status().message();
  faults_.plan_error = false;
  request("r2");  // a stopped executive takes the next request
  EXPECT_TRUE(wait_for_state("DONE", 30.0)) << status().message();
}

TEST_F(ScanExecutiveComponent, SafetyStopStopsMidScanAndHolds) {
  start_executive({{"local_speed_mm_s", "0.5"}});
  request("r1");
  ASSERT_TRUE(wait_for_state("LOCAL"));
  publish_stop();
  ASSERT_TRUE(wait_for_state("STOPPED", 2.0));
  EXPECT_NE(status().message().find("foot pedal"), std::string::npos) << status().message();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::lock_guard<std::mutex> lock(mutex_);
  EXPECT_TRUE(path_.empty()) << "a stopped executive must leave the servo nothing to follow";
}

TEST_F(ScanExecutiveComponent, APsmFaultIsAFault) {
  start_executive({{"local_speed_mm_s", "0.5"}});
  request("r1");
  ASSERT_TRUE(wait_for_state("LOCAL"));
  crtk_msgs::msg::OperatingState state;
  state.state("FAULT");
  state_pub_->publish(state);
  ASSERT_TRUE(wait_for_state("FAULT", 2.0));
  EXPECT_NE(status().message().find("FAULT"), std::string::npos) << status().message();
}

TEST_F(ScanExecutiveComponent, TrackingLostMidScanStopsAfterTheHoldTimeout) {
  start_executive({{"local_speed_mm_s", "0.5"}});
  request("r1");
  ASSERT_TRUE(wait_until([&] { return status().state() == "LOCAL" && status().coverage_fraction() > 0.0; }, kWaitS));
  faults_.servo_holding = true;
  ASSERT_TRUE(wait_for_state("STOPPED", 3.0));
  EXPECT_NE(status().message().find("tracking lost"), std::string::npos) << status().message();
  EXPECT_GT(status().coverage_fraction(), 0.0) << "the coverage so far is kept";
}

TEST_F(ScanExecutiveComponent, NoContactStopsSaying) {
  start_executive();
  faults_.no_contact = true;
  request("r1");
  ASSERT_TRUE(wait_for_state("STOPPED", 10.0));
  EXPECT_NE(status().message().find("no pCLE contact"), std::string::npos) << status().message();
}

TEST_F(ScanExecutiveComponent, AnUnreachableStartPoseStops) {
  start_executive();
  faults_.frozen = true;
  request("r1");
  ASSERT_TRUE(wait_for_state("STOPPED", 10.0));
  EXPECT_NE(status().message().find("unreachable"), std::string::npos) << status().message();
}

TEST_F(ScanExecutiveComponent, BadParametersAreRejectedNamingTheKey) {
  auto build = [&](const std::string& key, const std::string& value) -> std::string {
    core::Params params("scan_executive", {});
    params.set(key, value, "test");
    core::Node node(*context_, "scan_executive_bad", params);
    try {
      scan::ScanExecutiveComponent component(node, node.params());
    } catch (const core::ParameterError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(build("global_speed_mm_s", "0").find("global_speed_mm_s"), std::string::npos);
  EXPECT_NE(build("standby_pose", "[1, 2]").find("standby_pose"), std::string::npos);
  EXPECT_NE(build("standby_pose", "[0, 0, 0.05, 0, 0, 0.5, 0.5]").find("standby_pose"), std::string::npos);
  EXPECT_NE(build("gap_view_radius_um", "121").find("gap_view_radius_um"), std::string::npos);
  EXPECT_NE(build("gap_view_dwell_s", "-0.1").find("gap_view_dwell_s"), std::string::npos);
  // 80 um of view radius leaves room for 40 um of margin in a 120 um view, not for 50.
  const std::string margin = build("gap_margin_um", "50");
  EXPECT_NE(margin.find("gap_view_radius_um"), std::string::npos) << margin;
  EXPECT_NE(margin.find("gap_margin_um"), std::string::npos) << margin;
}

}  // namespace
