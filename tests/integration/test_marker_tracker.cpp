// marker_tracker as a real process beside the simulator: the poses it publishes match the
// sim's truth, the probe tip follows the probe-tip calibration, bad images give a status (never
// a pose), and tracking carries on by itself when good images return.
#include "child_process.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/core/params.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/marker/pose_errors.hpp"
#include "endoscan/sim/world.hpp"
#include "scenario.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>

namespace {

using endoscan::test::ChildProcess;
using Q = endoscan::core::QosProfile;
using Eigen::Isometry3d;

std::string scenario_file() { return std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml"; }

std::map<std::string, std::string> environment(int domain) {
  return {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}};
}

/// The scenario's true T_M^D (the instrument geometry the sim renders).
Isometry3d true_marker_tip() {
  endoscan::core::Params params = endoscan::core::ParameterFiles::load({scenario_file()}).for_node("sim");
  endoscan::sim::SimRates rates;
  const endoscan::sim::WorldConfig config = endoscan::sim::declare_scenario(params, &rates);
  const endoscan::sim::Instrument instrument(config.instrument, endoscan::sim::Marker::load(config.marker_file));
  return instrument.T_M_D();
}

using endoscan::marker::rotation_error_deg;

/// Everything the test listens to, filled on the node's executor thread.
struct Inbox {
  std::mutex mutex;
  std::vector<std::pair<std::int64_t, Isometry3d>> marker, tip;
  std::optional<geometry_msgs::msg::PoseWithCovarianceStamped> tip_with_covariance;
  std::optional<Isometry3d> true_marker, true_tip;
  std::vector<endoscan_msgs::msg::MarkerStatus> statuses;
  int count(const std::string& state) {
    std::lock_guard<std::mutex> lock(mutex);
    int n = 0;
    for (const auto& s : statuses) n += s.state() == state ? 1 : 0;
    return n;
  }
};

Isometry3d to_pose(const geometry_msgs::msg::Pose& msg) {
  Isometry3d pose = Isometry3d::Identity();
  EXPECT_TRUE(endoscan::geometry::from_pose_msg(msg, &pose));
  return pose;
}

class MarkerTrackerProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = endoscan::test::random_domain_id();
    dir_ = "/tmp/endoscan_marker_tracker_" + std::to_string(getpid());
    std::filesystem::create_directories(dir_);
    endoscan::core::ContextOptions options;
    options.domain_id = domain_;
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "marker_test", endoscan::core::Params());
    subscribe();
    bad_image_ = node_->create_publisher<sensor_msgs::msg::Image>("/stereo/left/image_raw", Q::sensor_data());
    node_->start();
  }
  void TearDown() override {
    node_->stop();
    std::filesystem::remove_all(dir_);
  }

  void subscribe() {
    auto keep = [this](auto sub) { subscriptions_.push_back(sub); };
    Inbox& in = inbox_;
    using geometry_msgs::msg::PoseStamped;
    keep(node_->create_subscription<PoseStamped>("/probe/marker_pose", Q::sensor_data(), [&in](const PoseStamped& m) {
      std::lock_guard<std::mutex> lock(in.mutex);
      in.marker.emplace_back(endoscan::core::from_time_msg(m.header().stamp()), to_pose(m.pose()));
    }));
    keep(node_->create_subscription<PoseStamped>("/probe/camera_pose", Q::sensor_data(), [&in](const PoseStamped& m) {
      std::lock_guard<std::mutex> lock(in.mutex);
      in.tip.emplace_back(endoscan::core::from_time_msg(m.header().stamp()), to_pose(m.pose()));
    }));
    keep(node_->create_subscription<geometry_msgs::msg::PoseWithCovarianceStamped>(
        "/probe/camera_pose_with_covariance", Q::sensor_data(), [&in](const geometry_msgs::msg::PoseWithCovarianceStamped& m) {
          std::lock_guard<std::mutex> lock(in.mutex);
          in.tip_with_covariance = m;
        }));
    keep(node_->create_subscription<PoseStamped>("/sim/truth/marker", Q::default_profile(), [&in](const PoseStamped& m) {
      std::lock_guard<std::mutex> lock(in.mutex);
      in.true_marker = to_pose(m.pose());
    }));
    keep(node_->create_subscription<PoseStamped>("/sim/truth/probe_tip", Q::default_profile(), [&in](const PoseStamped& m) {
      std::lock_guard<std::mutex> lock(in.mutex);
      in.true_tip = to_pose(m.pose());
    }));
    keep(node_->create_subscription<endoscan_msgs::msg::MarkerStatus>(
        "/probe/marker_status", Q::default_profile(), [&in](const endoscan_msgs::msg::MarkerStatus& m) {
          std::lock_guard<std::mutex> lock(in.mutex);
          in.statuses.push_back(m);
        }));
  }

  std::unique_ptr<ChildProcess> start_tracker(const std::string& probe_tip_file) {
    return std::make_unique<ChildProcess>(
        std::vector<std::string>{ENDOSCAN_EXE, "run", "marker_tracker", "-p", "probe_tip_file:=" + (probe_tip_file.empty() ? std::string("''") : probe_tip_file)},
        environment(domain_));
  }
  std::unique_ptr<ChildProcess> start_sim() {
    return std::make_unique<ChildProcess>(
        std::vector<std::string>{ENDOSCAN_EXE, "sim", "--scenario", scenario_file(), "-p", "pcle.port:=0"},
        environment(domain_));
  }
  std::string write_true_probe_tip() {
    endoscan::marker::ProbeTipCalibration calibration;
    calibration.T_marker_tip = true_marker_tip();
    calibration.created = "test";
    std::string path = dir_ + "/probe_tip.yaml";
    EXPECT_TRUE(endoscan::marker::write_probe_tip_calibration(path, calibration));
    return path;
  }

  int domain_ = 0;
  std::string dir_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  Inbox inbox_;
  std::vector<std::shared_ptr<endoscan::core::SubscriptionBase>> subscriptions_;
  std::shared_ptr<endoscan::core::Publisher<sensor_msgs::msg::Image>> bad_image_;
};

TEST_F(MarkerTrackerProcess, PosesMatchTheSimsTruthAndTheTipFollowsTheCalibration) {
  const auto sim = start_sim();
  const auto tracker = start_tracker(write_true_probe_tip());
  auto enough = [&] {
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    return inbox_.marker.size() >= 10 && inbox_.tip.size() >= 10 && inbox_.true_marker && inbox_.true_tip &&
           inbox_.tip_with_covariance;
  };
  ASSERT_TRUE(endoscan::test::wait_until(enough, 60.0)) << tracker->output() << sim->output();
  std::lock_guard<std::mutex> lock(inbox_.mutex);
  // The arm stands still (unpowered): every pose is compared with the one truth.
  for (const auto& [stamp_ns, pose] : inbox_.marker) {
    EXPECT_LT((pose.translation() - inbox_.true_marker->translation()).norm() * 1e3, 1.0) << stamp_ns;
    EXPECT_LT(rotation_error_deg(pose, *inbox_.true_marker), 1.5) << stamp_ns;
  }
  for (const auto& [stamp_ns, pose] : inbox_.tip) {
    EXPECT_LT((pose.translation() - inbox_.true_tip->translation()).norm() * 1e3, 2.0) << stamp_ns;
  }
  const auto& cov = inbox_.tip_with_covariance->pose().covariance();
  EXPECT_EQ(inbox_.tip_with_covariance->header().frame_id(), "camera");
  for (int i = 0; i < 6; ++i) EXPECT_GT(cov[static_cast<std::size_t>(7 * i)], 0.0) << "variance " << i;
  // Position standard deviations of a good pose are well below a millimetre.
  EXPECT_LT(std::sqrt(cov[0]), 1e-3);
  const auto& status = inbox_.statuses.back();
  EXPECT_TRUE(status.pose_valid()) << status.state() << ": " << status.message();
  EXPECT_GE(status.dots_used(), 5U);
  EXPECT_EQ(status.dots_total(), 11U);
  EXPECT_GT(status.processing_ms(), 0.0);
}

TEST_F(MarkerTrackerProcess, BadImagesGiveAStatusNeverAPoseAndTrackingResumes) {
  const auto sim = start_sim();
  const auto tracker = start_tracker("");
  ASSERT_TRUE(endoscan::test::wait_until([&] { return inbox_.count("tracking") + inbox_.count("reacquired") > 3; }, 60.0))
      << tracker->output() << sim->output();
  sensor_msgs::msg::Image mono16;
  mono16.encoding("mono16");
  mono16.width(720);
  mono16.height(576);
  mono16.step(2 * 720);
  mono16.data(std::vector<std::uint8_t>(std::size_t{2} * 720 * 576, 100));
  sensor_msgs::msg::Image small;
  small.encoding("bgr8");
  small.width(64);
  small.height(48);
  small.step(3 * 64);
  small.data(std::vector<std::uint8_t>(std::size_t{3} * 64 * 48, 200));
  for (int i = 0; i < 10 && inbox_.count("bad_image") < 2; ++i) {
    bad_image_->publish(mono16);
    bad_image_->publish(small);
    endoscan::test::wait_until([&] { return inbox_.count("bad_image") >= 2; }, 0.5);
  }
  ASSERT_GE(inbox_.count("bad_image"), 2) << tracker->output();
  std::size_t marker_poses_before = 0;
  {
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    for (const auto& s : inbox_.statuses) {
      if (s.state() == "bad_image") {
        EXPECT_FALSE(s.pose_valid());
        EXPECT_FALSE(s.message().empty());
      }
    }
    marker_poses_before = inbox_.marker.size();
  }
  // Good frames keep coming from the sim: poses carry on, each still right.
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(inbox_.mutex);
        return inbox_.marker.size() > marker_poses_before + 5 && inbox_.true_marker;
      },
      30.0))
      << tracker->output();
  std::lock_guard<std::mutex> lock(inbox_.mutex);
  EXPECT_LT((inbox_.marker.back().second.translation() - inbox_.true_marker->translation()).norm() * 1e3, 1.0);
  EXPECT_TRUE(inbox_.tip.empty()) << "no probe-tip file: no /probe/camera_pose";
}

}  // namespace
