// `endoscan calibrate hand-eye` and `calibrate probe-tip` against the running simulator and
// marker_tracker: they move the arm over DDS, and what they write predicts the sim's truth
// (hand-eye: the marker from kinematics, as the paper's Table III; probe tip: T_M^D itself).
#include "child_process.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/core/params.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/marker/pose_errors.hpp"
#include "endoscan/marker/hand_eye.hpp"
#include "endoscan/sim/world.hpp"
#include "scenario.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>

namespace {

using endoscan::test::ChildProcess;
using Eigen::Isometry3d;
using Q = endoscan::core::QosProfile;

std::string scenario_file() { return std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml"; }

std::map<std::string, std::string> environment(int domain) {
  return {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}};
}

Isometry3d true_marker_tip() {
  endoscan::core::Params params = endoscan::core::ParameterFiles::load({scenario_file()}).for_node("sim");
  endoscan::sim::SimRates rates;
  const endoscan::sim::WorldConfig config = endoscan::sim::declare_scenario(params, &rates);
  return endoscan::sim::Instrument(config.instrument, endoscan::sim::Marker::load(config.marker_file)).T_M_D();
}

using endoscan::marker::rotation_error_deg;

/// The arm's measured_cp and the sim's true marker pose, as they arrive.
struct Latest {
  std::mutex mutex;
  std::optional<Isometry3d> measured_cp, true_marker;
};

class CalibrateMarkerCli : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = endoscan::test::random_domain_id();
    dir_ = "/tmp/endoscan_calibrate_marker_" + std::to_string(getpid());
    std::filesystem::create_directories(dir_);
    endoscan::core::ContextOptions options;
    options.domain_id = domain_;
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "calibrate_test", endoscan::core::Params());
    auto store = [](std::optional<Isometry3d>* slot, std::mutex* mutex) {
      return [slot, mutex](const geometry_msgs::msg::PoseStamped& m) {
        Isometry3d pose;
        if (!endoscan::geometry::from_pose_msg(m.pose(), &pose)) return;
        std::lock_guard<std::mutex> lock(*mutex);
        *slot = pose;
      };
    };
    cp_sub_ = node_->create_subscription<geometry_msgs::msg::PoseStamped>(
        "/PSM1/measured_cp", Q::default_profile(), store(&latest_.measured_cp, &latest_.mutex));
    truth_sub_ = node_->create_subscription<geometry_msgs::msg::PoseStamped>(
        "/sim/truth/marker", Q::default_profile(), store(&latest_.true_marker, &latest_.mutex));
    node_->start();
  }
  void TearDown() override {
    node_->stop();
    std::filesystem::remove_all(dir_);
  }

  int domain_ = 0;
  std::string dir_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  Latest latest_;
  std::shared_ptr<endoscan::core::Subscription<geometry_msgs::msg::PoseStamped>> cp_sub_, truth_sub_;
};

TEST_F(CalibrateMarkerCli, HandEyeThenProbeTipPredictTheSimsTruth) {
  ChildProcess sim({ENDOSCAN_EXE, "sim", "--scenario", scenario_file(), "-p", "pcle.port:=0"}, environment(domain_));
  ChildProcess tracker({ENDOSCAN_EXE, "run", "marker_tracker", "-p", "probe_tip_file:=''"}, environment(domain_));
  const std::string hand_eye_file = dir_ + "/calib/hand_eye.yaml";
  ChildProcess hand_eye({ENDOSCAN_EXE, "calibrate", "hand-eye", "--out", hand_eye_file, "--poses", "8", "--samples", "3"},
                        environment(domain_));
  ASSERT_EQ(hand_eye.wait(150.0), 0) << hand_eye.output() << tracker.output();
  EXPECT_NE(hand_eye.output().find("pose 8/8"), std::string::npos) << hand_eye.output();
  endoscan::marker::HandEyeCalibration calibration;
  ASSERT_TRUE(endoscan::marker::read_hand_eye_calibration(hand_eye_file, &calibration));
  EXPECT_GE(calibration.result.samples, 6);

  // Table III in one pose: the arm is back at its start; predict the marker from kinematics.
  ASSERT_TRUE(endoscan::test::wait_until([&] {
    std::lock_guard<std::mutex> lock(latest_.mutex);
    return latest_.measured_cp && latest_.true_marker;
  }, 20.0));
  {
    std::lock_guard<std::mutex> lock(latest_.mutex);
    const Isometry3d predicted = endoscan::marker::predict_camera_marker(calibration.result, *latest_.measured_cp);
    EXPECT_LT((predicted.translation() - latest_.true_marker->translation()).norm() * 1e3, 2.5);
    EXPECT_LT(rotation_error_deg(predicted, *latest_.true_marker), 3.0);
  }

  // Probe tip, as a real dVRK must do it today (--divot off): the arm turns about its NOMINAL tip,
  // so the arm's kinematic errors move the true tip and bias the pivot (0.9 mm on this arm).
  const Isometry3d truth = true_marker_tip();
  const std::string nominal_file = dir_ + "/calib/probe_tip_nominal.yaml";
  ChildProcess nominal({ENDOSCAN_EXE, "calibrate", "probe-tip", "--out", nominal_file, "--poses", "8", "--samples", "3",
                        "--divot", "off"},
                       environment(domain_));
  ASSERT_EQ(nominal.wait(150.0), 0) << nominal.output() << tracker.output();
  endoscan::marker::ProbeTipCalibration tip;
  ASSERT_TRUE(endoscan::marker::read_probe_tip_calibration(nominal_file, &tip));
  EXPECT_LT((tip.T_marker_tip.translation() - truth.translation()).norm() * 1e3, 1.5) << nominal.output();
  EXPECT_EQ(tip.method, "pivot+design");

  // The default on the sim: the tip seated in the sim's divot, the pivot is physical and exact
  // up to the tracker's noise.
  const std::string probe_tip_file = dir_ + "/calib/probe_tip.yaml";
  ChildProcess probe_tip({ENDOSCAN_EXE, "calibrate", "probe-tip", "--out", probe_tip_file,
                          "--poses", "8", "--samples", "3"},
                         environment(domain_));
  ASSERT_EQ(probe_tip.wait(150.0), 0) << probe_tip.output() << tracker.output();
  EXPECT_NE(probe_tip.output().find("tip seated in the simulator's divot"), std::string::npos) << probe_tip.output();
  ASSERT_TRUE(endoscan::marker::read_probe_tip_calibration(probe_tip_file, &tip));
  EXPECT_LT((tip.T_marker_tip.translation() - truth.translation()).norm() * 1e3, 0.1) << probe_tip.output();
  // The axis comes from the adapter's design (the sim builds it as designed).
  EXPECT_LT(rotation_error_deg(tip.T_marker_tip, truth), 0.01);
  EXPECT_EQ(tip.method, "divot-pivot+design");
  EXPECT_LT(tip.residual_mm_rms, 0.1);
}

TEST_F(CalibrateMarkerCli, WithoutAnArmItSaysWhatToStart) {
  ChildProcess hand_eye({ENDOSCAN_EXE, "calibrate", "hand-eye", "--out", dir_ + "/h.yaml", "--connect-timeout-s", "3"},
                        {{"ROS_DOMAIN_ID", std::to_string(domain_)}, {"ROS_LOCALHOST_ONLY", "1"}});
  // The message must name what was missing.
  EXPECT_EQ(hand_eye.wait(30.0), 2) << hand_eye.output();
  EXPECT_NE(hand_eye.output().find("is the sim or the dVRK running?"), std::string::npos) << hand_eye.output();
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/h.yaml"));
}

}  // namespace
