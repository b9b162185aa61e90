// The main job's launch file (bringup/sim_one_box.yaml) as the user starts it: every
// component comes up, the surface is built at start, and nothing reads the ground truth.
#include "child_process.hpp"

#include "endoscan/core/graph.hpp"
#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <atomic>
#include <filesystem>
#include <fstream>

namespace {

using endoscan::test::ChildProcess;

/// The launch file with absolute parameter paths and the sim's fixed pCLE port replaced by
/// an ephemeral one, so that tests can run in parallel.
std::string test_launch_file(const std::string& path) {
  const std::string bringup = std::string(ENDOSCAN_SOURCE_DIR) + "/bringup/";
  YAML::Node launch = YAML::LoadFile(bringup + "sim_one_box.yaml");
  for (YAML::Node process : launch["processes"]) {
    for (YAML::Node component : process["components"]) {
      if (component["params"]) component["params"] = bringup + component["params"].as<std::string>();
      if (component["component"].as<std::string>() == "sim") component["parameters"]["pcle.port"] = "0";
    }
  }
  std::ofstream(path) << launch;
  return path;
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
}

}  // namespace
