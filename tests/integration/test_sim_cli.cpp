// `endoscan sim` from the command line: scenario errors, snapshots, and simulated time.
#include "child_process.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>

namespace {

using endoscan::test::ChildProcess;

std::string scenario(const char* name) {
  return std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/" + name;
}
std::string data(const char* name) { return std::string(TEST_DATA_DIR) + "/" + name; }
std::map<std::string, std::string> environment(int domain) {
  return {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}};
}

TEST(SimCli, OutOfRangeScenarioValueNamesFileKeyAndReason) {
  ChildProcess sim({ENDOSCAN_EXE, "sim", "--scenario", data("bad_scenario.yaml")},
                   environment(endoscan::test::random_domain_id()));
  EXPECT_EQ(sim.wait(30.0), 2) << sim.output();
  EXPECT_NE(sim.output().find("bad_scenario.yaml: tissue.distance_mm: 250 is above the maximum 100"),
            std::string::npos)
      << sim.output();
}

TEST(SimCli, UnknownScenarioKeyIsRejected) {
  ChildProcess sim({ENDOSCAN_EXE, "sim", "--scenario", data("typo_scenario.yaml")},
                   environment(endoscan::test::random_domain_id()));
  EXPECT_EQ(sim.wait(30.0), 2) << sim.output();
  EXPECT_NE(sim.output().find("typo_scenario.yaml: tissue.textur: unknown parameter of node 'sim'"),
            std::string::npos)
      << sim.output();
}

TEST(SimCli, SnapshotWritesEveryDevicesViewAndTheSurface) {
  const std::string out = "/tmp/endoscan_snapshot_" + std::to_string(getpid());
  ChildProcess snap({ENDOSCAN_EXE, "sim", "snapshot", "--scenario", scenario("kidney_phantom.yaml"),
                     "--out", out, "--tip-x-mm", "2", "--tip-y-mm", "-1"});
  ASSERT_EQ(snap.wait(120.0), 0) << snap.output();
  const cv::Mat left = cv::imread(out + "/left.png", cv::IMREAD_UNCHANGED);
  const cv::Mat pcle = cv::imread(out + "/pcle.png", cv::IMREAD_UNCHANGED);
  const cv::Mat depth = cv::imread(out + "/depth.tiff", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(left.cols, 720);
  EXPECT_EQ(left.rows, 576);
  EXPECT_EQ(left.type(), CV_8UC3);
  ASSERT_EQ(pcle.type(), CV_8UC1);
  EXPECT_EQ(pcle.cols, 300);
  // In contact the endomicroscope sees tissue, not just the dark offset and read noise.
  EXPECT_GT(cv::mean(pcle)[0], 20.0);
  ASSERT_EQ(depth.type(), CV_32FC1);
  const float centre_depth_m = depth.at<float>(288, 360);
  EXPECT_GT(centre_depth_m, 0.050F);
  EXPECT_LT(centre_depth_m, 0.100F);
  std::ifstream ply(out + "/surface.ply");
  std::string magic;
  ply >> magic;
  EXPECT_EQ(magic, "ply");
  std::ifstream truth(out + "/truth.yaml");
  std::stringstream text;
  text << truth.rdbuf();
  EXPECT_NE(text.str().find("contact_distance_um"), std::string::npos);
  std::filesystem::remove_all(out);
}

TEST(SimCli, ClockRunsAtTheRequestedFractionOfRealTime) {
  const int domain = endoscan::test::random_domain_id();
  ChildProcess sim({ENDOSCAN_EXE, "sim", "--scenario", scenario("kidney_phantom.yaml"), "-p",
                    "pcle.port:=0", "-p", "time.real_time_factor:=0.25",
                    // A light world (1 Hz cameras), so that even an ASan build on a loaded
                    // machine can keep the pace: this tests the pacing, not rendering speed.
                    "-p", "rates.camera_hz:=1", "-p", "rates.pcle_hz:=1"},
                   environment(domain));
  endoscan::core::ContextOptions options;
  options.domain_id = domain;
  options.transport.localhost_only = true;
  std::unique_ptr<endoscan::core::Context> context;
  ASSERT_TRUE(endoscan::core::Context::create(options, &context).is_ok());
  endoscan::core::Node node(*context, "clock_test", endoscan::core::Params());
  std::atomic<std::int64_t> sim_ns{0};
  auto sub = node.create_subscription<rosgraph_msgs::msg::Clock>(
      "/clock", endoscan::core::QosProfile::sensor_data(),
      [&](const rosgraph_msgs::msg::Clock& msg) { sim_ns = endoscan::core::from_time_msg(msg.clock()); });
  node.start();
  ASSERT_TRUE(endoscan::test::wait_until([&] { return sim_ns.load() != 0; }, 60.0)) << sim.output();
  const std::int64_t sim_start = sim_ns.load();
  const auto wall_start = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(4));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double sim_s = static_cast<double>(sim_ns.load() - sim_start) * 1e-9;
  node.stop();
  // Slower than real time is reachable even on a loaded machine or under ASan; a stall makes
  // the simulator fall behind (it never fast-forwards), so only the lower bound is loose.
  EXPECT_LE(sim_s / wall_s, 0.27) << "simulated " << sim_s << " s in " << wall_s << " s";
  EXPECT_GE(sim_s / wall_s, 0.15) << "simulated " << sim_s << " s in " << wall_s << " s";
}

}  // namespace
