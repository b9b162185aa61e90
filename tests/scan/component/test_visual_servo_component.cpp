// The visual_servo component in-process on a real Node, against a fake arm over DDS: the arm
// goes wherever servo_cp says, but the camera sees its tip through a base-to-camera transform
// 1 mm and 0.6 deg off the calibration (the kinematic error visual servoing exists for). The
// servo must follow a timed /servo/path through that error, on a camera pose 60 ms late, keep every command within the
// step limit, hold on a stale /probe/pose, stop at once on /safety/stop, and send nothing
// while the PSM is not ENABLED and homed.
#include "child_process.hpp"
#include "depth_servo_shell.hpp"
#include "visual_servo_component.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/marker/calibration_yaml.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace {

using endoscan::test::wait_until;
using Q = endoscan::core::QosProfile;
namespace core = endoscan::core;
namespace geometry = endoscan::geometry;
constexpr double kWaitS = 20.0;
constexpr std::int64_t kMs = 1'000'000;
const std::string kCalib = std::string(ENDOSCAN_SOURCE_DIR) + "/config/calib/";

struct Calibration {
  Eigen::Isometry3d T_camera_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_ee_tip = Eigen::Isometry3d::Identity();
};

Calibration load_calibration() {
  endoscan::marker::HandEyeCalibration hand_eye;
  endoscan::marker::ProbeTipCalibration tip;
  EXPECT_TRUE(endoscan::marker::read_hand_eye_calibration(kCalib + "hand_eye.yaml", &hand_eye));
  EXPECT_TRUE(endoscan::marker::read_probe_tip_calibration(kCalib + "probe_tip.yaml", &tip));
  return {hand_eye.result.T_camera_base, hand_eye.result.T_ee_marker * tip.T_marker_tip};
}

/// The arm: setpoint = the last servo_cp; the camera's view of it is off by a fixed error.
struct FakeArm {
  std::mutex mutex;
  Eigen::Isometry3d setpoint = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_camera_base_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_ee_tip = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> commands;
  std::vector<std::int64_t> command_stamps_ns;
  std::atomic<bool> publish_pose{true};

  Eigen::Isometry3d true_tip() {
    std::lock_guard<std::mutex> lock(mutex);
    return T_camera_base_true * setpoint * T_ee_tip;
  }
  std::size_t command_count() {
    std::lock_guard<std::mutex> lock(mutex);
    return commands.size();
  }
};

class VisualServoComponent : public ::testing::Test {
 protected:
  void SetUp() override {
    calibration_ = load_calibration();
    arm_.T_ee_tip = calibration_.T_ee_tip;
    // A 1 mm, 0.6 deg error between the calibration and the truth.
    arm_.T_camera_base_true = Eigen::Translation3d(0.0006, -0.0005, 0.0006) *
                              Eigen::AngleAxisd(0.6 * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized()) *
                              calibration_.T_camera_base;
    // The start: the tip 60 mm in front of the camera, looking along its axis.
    Eigen::Isometry3d tip_in_camera = Eigen::Isometry3d::Identity();
    tip_in_camera.translation() = Eigen::Vector3d(0.0, 0.0, 0.06);
    arm_.setpoint = calibration_.T_camera_base.inverse() * tip_in_camera * calibration_.T_ee_tip.inverse();
    core::ContextOptions options;
    options.domain_id = endoscan::test::random_domain_id();
    options.transport.localhost_only = true;
    ASSERT_TRUE(core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<core::Node>(*context_, "servo_test", core::Params());
    create_endpoints();
    node_->start();
  }
  void TearDown() override {
    running_ = false;
    if (arm_thread_.joinable()) arm_thread_.join();
    if (servo_node_) servo_node_->stop();
    component_.reset();
    servo_node_.reset();
    if (node_) node_->stop();
  }

  void create_endpoints() {
    measured_pub_ = node_->create_publisher<geometry_msgs::msg::PoseStamped>("/PSM1/measured_cp", Q::default_profile());
    pose_pub_ = node_->create_publisher<geometry_msgs::msg::PoseWithCovarianceStamped>("/probe/pose", Q::default_profile());
    marker_pub_ = node_->create_publisher<endoscan_msgs::msg::MarkerStatus>("/probe/marker_status", Q::default_profile());
    state_pub_ = node_->create_publisher<crtk_msgs::msg::OperatingState>("/PSM1/operating_state", Q::latched());
    path_pub_ = node_->create_publisher<nav_msgs::msg::Path>("/servo/path", Q::latched());
    stop_pub_ = node_->create_publisher<endoscan_msgs::msg::SafetyStop>("/safety/stop", Q::latched());
    servo_sub_ = node_->create_subscription<geometry_msgs::msg::PoseStamped>(
        "/PSM1/servo_cp", Q::command(), [this](const geometry_msgs::msg::PoseStamped& m) {
          Eigen::Isometry3d pose;
          ASSERT_TRUE(geometry::from_pose_msg(m.pose(), &pose));
          std::lock_guard<std::mutex> lock(arm_.mutex);
          arm_.setpoint = pose;
          arm_.commands.push_back(pose);
          arm_.command_stamps_ns.push_back(core::from_time_msg(m.header().stamp()));
        });
    status_sub_ = node_->create_subscription<crtk_msgs::msg::StringStamped>(
        "/servo/status", Q::default_profile(), [this](const crtk_msgs::msg::StringStamped& m) {
          std::lock_guard<std::mutex> lock(status_mutex_);
          status_ = m.string();
        });
  }

  void start_servo(const std::vector<std::pair<std::string, std::string>>& values = {}) {
    core::Params params("visual_servo", {});
    params.set("depth_servo", "false", "test");
    for (const auto& [key, value] : values) params.set(key, value, "test");
    servo_node_ = std::make_unique<core::Node>(*context_, "visual_servo", params);
    component_ = std::make_unique<endoscan::scan::VisualServoComponent>(*servo_node_, servo_node_->params());
    servo_node_->params().check_all_declared();
    servo_node_->start();
    ASSERT_TRUE(wait_until([&] { return path_pub_->matched_count() > 0 && servo_sub_->matched_count() > 0 &&
                                        pose_pub_->matched_count() > 0 && measured_pub_->matched_count() > 0; },
                           kWaitS));
    publish_state("ENABLED", true);
    arm_thread_ = std::thread([this] { run_arm(); });
  }

  void publish_state(const std::string& state, bool homed) {
    crtk_msgs::msg::OperatingState msg;
    msg.state(state);
    msg.is_homed(homed);
    state_pub_->publish(msg);
  }

  // 100 Hz: measured_cp, the camera's (true) tip pose as it was kCameraLatency ago (the
  // marker tracker's and the filter's delay, which makes a servo that ignores it ring) and
  // the tracker's status.
  void run_arm() {
    constexpr std::size_t kCameraLatencySteps = 6;  // 60 ms
    std::deque<Eigen::Isometry3d> seen;
    while (running_) {
      const std::int64_t now_ns = core::Clock().now_ns();
      Eigen::Isometry3d setpoint;
      {
        std::lock_guard<std::mutex> lock(arm_.mutex);
        setpoint = arm_.setpoint;
      }
      measured_pub_->publish(geometry::to_pose_stamped(setpoint, now_ns, "PSM1_base"));
      seen.push_back(arm_.true_tip());
      if (seen.size() > kCameraLatencySteps) seen.pop_front();
      if (arm_.publish_pose) {
        pose_pub_->publish(geometry::to_pose_with_covariance_stamped(
            seen.front(), geometry::Covariance6d::Identity() * 1e-10, now_ns, "camera"));
        endoscan_msgs::msg::MarkerStatus status;
        status.header().stamp(core::to_time_msg(now_ns));
        status.pose_valid(true);
        status.state("tracking");
        marker_pub_->publish(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  /// A straight line of `length_mm` along the camera's x from where the tip is, over duration_s.
  std::vector<Eigen::Isometry3d> send_line(double length_mm, double duration_s, int points = 11) {
    const Eigen::Isometry3d start = arm_.true_tip();
    nav_msgs::msg::Path msg;
    msg.header().frame_id("camera");
    const std::int64_t t0 = core::Clock().now_ns() + 200 * kMs;
    msg.header().stamp(core::to_time_msg(t0));
    std::vector<Eigen::Isometry3d> poses;
    for (int i = 0; i < points; ++i) {
      const double s = static_cast<double>(i) / (points - 1);
      Eigen::Isometry3d pose = start;
      pose.translation().x() += s * length_mm * 1e-3;
      poses.push_back(pose);
      const auto stamp = t0 + static_cast<std::int64_t>(s * duration_s * 1e9);
      msg.poses().push_back(geometry::to_pose_stamped(pose, stamp, "camera"));
    }
    path_pub_->publish(msg);
    return poses;
  }

  double error_to_mm(const Eigen::Isometry3d& target) {
    return 1e3 * (arm_.true_tip().translation() - target.translation()).norm();
  }
  std::string status() {
    std::lock_guard<std::mutex> lock(status_mutex_);
    return status_;
  }
  void publish_stop(bool active) {
    endoscan_msgs::msg::SafetyStop stop;
    stop.active(active);
    stop.source("test");
    stop.reason("injected");
    stop_pub_->publish(stop);
  }

  Calibration calibration_;
  FakeArm arm_;
  std::atomic<bool> running_{true};
  std::thread arm_thread_;
  std::mutex status_mutex_;
  std::string status_;
  std::unique_ptr<core::Context> context_;
  std::unique_ptr<core::Node> node_;
  std::unique_ptr<core::Node> servo_node_;
  std::unique_ptr<endoscan::scan::VisualServoComponent> component_;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseStamped>> measured_pub_;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseWithCovarianceStamped>> pose_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::MarkerStatus>> marker_pub_;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::OperatingState>> state_pub_;
  std::shared_ptr<core::Publisher<nav_msgs::msg::Path>> path_pub_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::SafetyStop>> stop_pub_;
  std::shared_ptr<core::Subscription<geometry_msgs::msg::PoseStamped>> servo_sub_;
  std::shared_ptr<core::Subscription<crtk_msgs::msg::StringStamped>> status_sub_;
};

TEST_F(VisualServoComponent, VisualServoingFollowsTheTimedPathThroughTheKinematicError) {
  start_servo();
  const auto line = send_line(2.0, 2.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1300));
  // Mid-path the tip trails the moving waypoint by little.
  const Eigen::Isometry3d mid = line[5];
  EXPECT_LT(std::abs(1e3 * (arm_.true_tip().translation().x() - mid.translation().x())), 0.3);
  ASSERT_TRUE(wait_until([&] { return error_to_mm(line.back()) < 0.02; }, 5.0))
      << "still " << error_to_mm(line.back()) << " mm from the end";
}

TEST_F(VisualServoComponent, KinematicsOnlyKeepsTheCalibrationError) {
  start_servo({{"mode", "km"}});
  const auto line = send_line(2.0, 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  const double error_mm = error_to_mm(line.back());
  EXPECT_GT(error_mm, 0.5) << "KM cannot see the 1 mm error";
  EXPECT_LT(error_mm, 2.0);
}

TEST_F(VisualServoComponent, EveryCommandStaysWithinTheStepLimit) {
  start_servo({{"max_step_mm", "0.2"}});
  const auto line = send_line(10.0, 0.01, 2);  // a 10 mm jump
  ASSERT_TRUE(wait_until([&] { return error_to_mm(line.back()) < 0.05; }, 10.0));
  std::lock_guard<std::mutex> lock(arm_.mutex);
  ASSERT_GT(arm_.commands.size(), 40U);
  // servo_cp is keep-last 1: a loaded reader may miss commands, so each received step is
  // held to the limit times the control periods between the two commands' stamps.
  for (std::size_t i = 1; i < arm_.commands.size(); ++i) {
    const double step_mm = 1e3 * (arm_.commands[i].translation() - arm_.commands[i - 1].translation()).norm();
    const double periods = std::max(1.0, std::round(static_cast<double>(arm_.command_stamps_ns[i] -
                                                                        arm_.command_stamps_ns[i - 1]) / (10.0 * kMs)));
    EXPECT_LE(step_mm, 0.2 * periods + 1e-6) << "command " << i;
  }
}

TEST_F(VisualServoComponent, AStalePoseHoldsAndReportsThenResumes) {
  start_servo();
  send_line(2.0, 4.0);
  ASSERT_TRUE(wait_until([&] { return arm_.command_count() > 20; }, kWaitS));
  arm_.publish_pose = false;
  std::this_thread::sleep_for(std::chrono::milliseconds(250));  // > pose_timeout_ms 100
  const std::size_t held = arm_.command_count();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_LE(arm_.command_count(), held + 2) << "commands went on without a fresh /probe/pose";
  EXPECT_TRUE(wait_until([&] { return status().rfind("hold", 0) == 0; }, 2.0)) << status();
  EXPECT_NE(status().find("stale_pose"), std::string::npos) << status();
  arm_.publish_pose = true;
  EXPECT_TRUE(wait_until([&] { return arm_.command_count() > held + 10; }, 2.0));
}

TEST_F(VisualServoComponent, SafetyStopHaltsAtOnceAndANewPathAfterReleaseResumes) {
  start_servo();
  send_line(2.0, 4.0);
  ASSERT_TRUE(wait_until([&] { return arm_.command_count() > 20; }, kWaitS));
  publish_stop(true);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const std::size_t stopped = arm_.command_count();
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_LE(arm_.command_count(), stopped + 1) << "commands after /safety/stop";
  EXPECT_TRUE(wait_until([&] { return status().rfind("stop", 0) == 0; }, 2.0)) << status();
  publish_stop(false);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_LE(arm_.command_count(), stopped + 1) << "a release alone must not restart motion";
  const auto line = send_line(1.0, 0.5);
  EXPECT_TRUE(wait_until([&] { return error_to_mm(line.back()) < 0.05; }, 5.0));
}

TEST_F(VisualServoComponent, NothingIsSentUnlessThePsmIsEnabledAndHomed) {
  start_servo();
  publish_state("DISABLED", true);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::size_t before = arm_.command_count();
  send_line(2.0, 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(arm_.command_count(), before);
  publish_state("ENABLED", false);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(arm_.command_count(), before) << "not homed";
  publish_state("ENABLED", true);
  EXPECT_TRUE(wait_until([&] { return arm_.command_count() > before + 10; }, 2.0));
}

TEST_F(VisualServoComponent, BadParametersAreRejectedNamingTheKey) {
  auto build = [&](const std::string& key, const std::string& value) -> std::string {
    core::Params params("visual_servo", {});
    params.set(key, value, "test");
    core::Node node(*context_, "visual_servo_bad", params);
    try {
      endoscan::scan::VisualServoComponent component(node, node.params());
    } catch (const core::ParameterError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(build("mode", "fast").find("mode"), std::string::npos);
  EXPECT_NE(build("max_step_mm", "-1").find("max_step_mm"), std::string::npos);
  EXPECT_NE(build("hand_eye_file", "/nonexistent.yaml").find("hand_eye_file"), std::string::npos);
  EXPECT_NE(build("outside_box", "ignore").find("outside_box"), std::string::npos);
}

// The arm's insertion reaches the depth servo at each pCLE frame's capture stamp: interpolated
// between measured_cp samples, the nearest within 50 ms past the newest, none beyond.
TEST(DepthServoShell, MeasuredInsertionReachesTheServoAtEachFramesStamp) {
  core::Params params("visual_servo", {});
  endoscan::scan::DepthServoShell shell(params);
  shell.reset();
  constexpr std::int64_t kMs = 1'000'000;
  for (std::int64_t t = 0; t <= 100; t += 10) shell.add_measured_offset(t * kMs, 0.001 * static_cast<double>(t));
  auto frame_at = [](std::int64_t stamp_ns) {
    sensor_msgs::msg::Image msg;
    msg.header().stamp(core::to_time_msg(stamp_ns));
    msg.encoding("mono8");
    msg.width(300);
    msg.height(300);
    msg.step(300);
    msg.data().resize(std::size_t{300} * 300);
    for (std::size_t i = 0; i < msg.data().size(); ++i) msg.data()[i] = static_cast<std::uint8_t>(60 + (i * 7919) % 120);
    return msg;
  };
  for (const std::int64_t ms : {5, 55, 95, 140, 200}) shell.on_image(frame_at(ms * kMs));
  // 5, 55, 95 lie between samples, 140 is 40 ms past the newest; 200 is too far: prediction.
  EXPECT_NE(shell.summary().find("5 pCLE frames (4 with the arm's measured depth)"), std::string::npos)
      << shell.summary();
  shell.reset();
  shell.on_image(frame_at(300 * kMs));
  EXPECT_NE(shell.summary().find("(4 with"), std::string::npos) << "reset() forgets the measurements: "
                                                                << shell.summary();
}

}  // namespace
