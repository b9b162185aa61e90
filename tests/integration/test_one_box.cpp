// The main job's launch file (bringup/sim_one_box.yaml) as the user starts it: every
// component comes up, the surface is built at start, and nothing reads the ground truth; and
// the autonomous scan in it stops safely, saying why, on each fault injected from outside: a
// target off the tissue, one out of reach, /safety/stop mid-scan (the mosaic so far kept), a
// PSM fault.
#include "child_process.hpp"
#include "launch_file.hpp"

#include "endoscan/core/graph.hpp"
#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace {

using endoscan::test::ChildProcess;

/// The launch file with absolute parameter paths, the sim's fixed pCLE port (and the bridge's)
/// replaced by one picked for this test (so that tests can run in parallel) and the mosaics
/// saved beside the file.
std::string test_launch_file(const std::string& path) {
  const std::string port = std::to_string(20000 + (getpid() * 7 + endoscan::test::random_domain_id()) % 20000);
  return endoscan::test::write_launch_file(std::string(ENDOSCAN_SOURCE_DIR) + "/bringup/sim_one_box.yaml", path,
                                           {{"sim", {{"pcle.port", port}}},
                                            {"pcle_bridge", {{"port", port}}},
                                            {"mosaicker", {{"save_dir", path + ".mosaics"}}}});
}

TEST(OneBox, SurfaceIsBuiltAtStartAndNothingReadsTheGroundTruth) {
  const int domain = endoscan::test::random_domain_id();
  const std::string file = test_launch_file("/tmp/endoscan_one_box_" + std::to_string(getpid()) + ".yaml");
  ChildProcess launch({ENDOSCAN_EXE, "launch", file},
                      {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}});
  endoscan::core::GraphWatcher graph;
  endoscan::core::ContextOptions options;
  options.domain_id = domain;
  options.transport.localhost_only = true;
  options.listener = &graph;
  std::unique_ptr<endoscan::core::Context> context;
  ASSERT_TRUE(endoscan::core::Context::create(options, &context).is_ok());
  endoscan::core::Node node(*context, "one_box_test", endoscan::core::Params());
  std::atomic<std::uint32_t> points{0};
  auto surface = node.create_subscription<sensor_msgs::msg::PointCloud2>(
      "/surface/points", endoscan::core::QosProfile::latched(),
      [&](const sensor_msgs::msg::PointCloud2& msg) { points = msg.width(); });
  node.start();
  ASSERT_TRUE(endoscan::test::wait_until([&] { return points.load() > 0; }, 60.0)) << launch.output();
  EXPECT_GT(points.load(), 8000U);
  ASSERT_TRUE(endoscan::test::wait_until([&] { return graph.topics().count("/sim/truth/probe_tip") == 1; }, 30.0));
  for (const auto& [topic, types] : graph.topics()) {
    if (topic.rfind("/sim/truth/", 0) != 0) continue;
    for (const auto& endpoint : graph.endpoints(topic)) {
      EXPECT_TRUE(endpoint.is_publisher) << "something subscribes to " << topic;
    }
  }
  EXPECT_TRUE(launch.running()) << launch.output();
  node.stop();
  EXPECT_EQ(launch.stop(5.0), 0) << launch.output();
  std::filesystem::remove(file);
  std::filesystem::remove_all(file + ".mosaics");
}

/// `endoscan scan <args>` against the launch on `domain`; the exit code and its output.
int scan(int domain, std::vector<std::string> args, std::string* output, double timeout_s = 60.0) {
  args.insert(args.begin(), {ENDOSCAN_EXE, "scan"});
  ChildProcess run(args, {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}});
  const int code = run.wait(timeout_s);
  *output = run.output();
  return code;
}

/// The test's view of the system: /scan/status and /mosaic/info, and a way to inject faults.
class SystemProbe {
 public:
  explicit SystemProbe(int domain) {
    endoscan::core::ContextOptions options;
    options.domain_id = domain;
    options.transport.localhost_only = true;
    EXPECT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "one_box_faults", endoscan::core::Params());
    using Q = endoscan::core::QosProfile;
    status_ = node_->create_subscription<endoscan_msgs::msg::ScanStatus>(
        "/scan/status", Q::default_profile(), [this](const endoscan_msgs::msg::ScanStatus& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          state_ = m.state();
        });
    info_ = node_->create_subscription<endoscan_msgs::msg::MosaicInfo>(
        "/mosaic/info", Q::default_profile(), [this](const endoscan_msgs::msg::MosaicInfo& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          frames_[m.region_id()] = m.frame_count();
        });
    error_ = node_->create_subscription<std_msgs::msg::String>(
        "/PSM1/error", Q::default_profile(), [this](const std_msgs::msg::String& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          psm_errors_ += "/PSM1/error: " + m.data() + "\n";
        });
    stop_ = node_->create_publisher<endoscan_msgs::msg::SafetyStop>("/safety/stop", Q::latched());
    servo_cp_ = node_->create_publisher<geometry_msgs::msg::PoseStamped>("/PSM1/servo_cp", Q::command());
    measured_ = node_->create_subscription<geometry_msgs::msg::PoseStamped>(
        "/PSM1/measured_cp", Q::default_profile(), [this](const geometry_msgs::msg::PoseStamped& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          measured_cp_ = m;
        });
    node_->start();
  }
  ~SystemProbe() { node_->stop(); }
  SystemProbe(const SystemProbe&) = delete;
  SystemProbe& operator=(const SystemProbe&) = delete;

  std::string state() {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_;
  }
  /// Every /PSM1/error so far, one per line: first in a failure message, since CI shows
  /// only the head of a long output.
  std::string psm_errors() {
    std::lock_guard<std::mutex> lock(mutex_);
    return psm_errors_.empty() ? "no /PSM1/error\n" : psm_errors_;
  }
  std::uint64_t mosaic_frames(const std::string& region) {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_.count(region) != 0 ? frames_[region] : 0;
  }
  void safety_stop(bool active) {
    endoscan_msgs::msg::SafetyStop msg;
    msg.active(active);
    msg.source("one_box_test");
    msg.reason("injected by the test");
    stop_->publish(msg);
  }
  /// A servo_cp 20 mm from where the arm is: the PSM refuses the jump and faults.
  void jump_the_arm() {
    geometry_msgs::msg::PoseStamped msg;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      msg = measured_cp_;
    }
    msg.pose().position().x(msg.pose().position().x() + 0.02);
    servo_cp_->publish(msg);
  }

 private:
  std::mutex mutex_;
  std::string state_;
  std::string psm_errors_;
  std::map<std::string, std::uint64_t> frames_;
  geometry_msgs::msg::PoseStamped measured_cp_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  std::shared_ptr<endoscan::core::Subscription<endoscan_msgs::msg::ScanStatus>> status_;
  std::shared_ptr<endoscan::core::Subscription<endoscan_msgs::msg::MosaicInfo>> info_;
  std::shared_ptr<endoscan::core::Subscription<geometry_msgs::msg::PoseStamped>> measured_;
  std::shared_ptr<endoscan::core::Subscription<std_msgs::msg::String>> error_;
  std::shared_ptr<endoscan::core::Publisher<endoscan_msgs::msg::SafetyStop>> stop_;
  std::shared_ptr<endoscan::core::Publisher<geometry_msgs::msg::PoseStamped>> servo_cp_;
};

TEST(OneBoxScan, EachInjectedFaultStopsTheScanSafelyAndSaysWhy) {
  const int domain = endoscan::test::random_domain_id();
  const std::string file = test_launch_file("/tmp/endoscan_one_box_scan_" + std::to_string(getpid()) + ".yaml");
  ChildProcess launch({ENDOSCAN_EXE, "launch", file},
                      {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}});
  SystemProbe system(domain);
  ASSERT_TRUE(endoscan::test::wait_until([&] { return system.state() == "STANDBY"; }, 90.0)) << launch.output();
  std::string out;
  // The image's top-left corner shows no tissue: the planner refuses, the executive stops.
  EXPECT_EQ(scan(domain, {"--target-px", "4,4", "--region", "off"}, &out), 1) << out;
  EXPECT_NE(out.find("not scanned: the planner says error"), std::string::npos) << out;
  // 0.3 m away: beyond max_travel_mm.
  EXPECT_EQ(scan(domain, {"--target-m", "0.05,0.0,0.3", "--region", "far"}, &out), 1) << out;
  EXPECT_NE(out.find("error:"), std::string::npos) << out;
  // /safety/stop once the local scan runs: STOPPED at once, the mosaic so far kept.
  {
    ChildProcess run({ENDOSCAN_EXE, "scan", "--target-px", "330,230", "--region", "stopped"},
                     {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}});
    ASSERT_TRUE(endoscan::test::wait_until([&] { return system.mosaic_frames("stopped") > 20; }, 90.0))
        << system.psm_errors() << run.output() << launch.output();
    system.safety_stop(true);
    EXPECT_EQ(run.wait(10.0), 1) << system.psm_errors() << run.output();
    EXPECT_NE(run.output().find("/safety/stop from one_box_test"), std::string::npos) << run.output();
    EXPECT_EQ(system.state(), "STOPPED");
    const std::uint64_t kept = system.mosaic_frames("stopped");
    EXPECT_GT(kept, 20U);
    system.safety_stop(false);
  }
  // A PSM fault during the next scan's approach: FAULT, the reason names the PSM.
  {
    ChildProcess run({ENDOSCAN_EXE, "scan", "--target-px", "470,260", "--region", "faulted"},
                     {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}});
    ASSERT_TRUE(endoscan::test::wait_until([&] { return system.state() == "GLOBAL"; }, 90.0))
        << system.psm_errors() << run.output() << launch.output();
    system.jump_the_arm();
    EXPECT_EQ(run.wait(10.0), 1) << run.output();
    EXPECT_NE(run.output().find("FAULT: the PSM is in FAULT"), std::string::npos) << run.output();
  }
  EXPECT_TRUE(launch.running()) << launch.output();
  EXPECT_EQ(launch.stop(5.0), 0) << launch.output();
  std::filesystem::remove(file);
  std::filesystem::remove_all(file + ".mosaics");
}

}  // namespace
