// The simulated twin as a real process: its dVRK-style CRTK interface over DDS, its
// endomicroscope frame server over TCP, and ground truth that nothing else reads.
#include "child_process.hpp"

#include "endoscan/core/graph.hpp"
#include "endoscan/core/node.hpp"
#include "endoscan/sim/frame_protocol.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <cstdlib>

namespace {

using endoscan::test::ChildProcess;
constexpr double kStartS = 60.0;

class Sim : public ::testing::Test {
 protected:
  void SetUp() override {
    const int domain = endoscan::test::random_domain_id();
    sim_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{ENDOSCAN_EXE, "sim", "--scenario",
                                 std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml",
                                 "-p", "pcle.port:=0"},
        std::map<std::string, std::string>{{"ROS_DOMAIN_ID", std::to_string(domain)},
                                           {"ROS_LOCALHOST_ONLY", "1"}});
    endoscan::core::ContextOptions options;
    options.domain_id = domain;
    options.transport.localhost_only = true;
    options.listener = &graph_;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "sim_test", endoscan::core::Params());
  }
  void TearDown() override {
    if (node_) node_->stop();
  }
  // The port the simulator logs ("frame server on 127.0.0.1:PORT"), or -1.
  int frame_server_port() {
    const std::string marker = "frame server on 127.0.0.1:";
    endoscan::test::wait_until(
        [&] { return sim_->output().find(marker) != std::string::npos; }, kStartS);
    const std::string output = sim_->output();
    const auto at = output.find(marker);
    return at == std::string::npos ? -1 : std::atoi(output.c_str() + at + marker.size());
  }

  endoscan::core::GraphWatcher graph_;
  std::unique_ptr<ChildProcess> sim_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
};

TEST_F(Sim, CrtkEnableHomeThenNanServoFaultsTheArm) {
  std::mutex mutex;
  crtk_msgs::msg::OperatingState state;
  bool have_state = false;
  auto sub = node_->create_subscription<crtk_msgs::msg::OperatingState>(
      "/PSM1/operating_state", endoscan::core::QosProfile::latched(),
      [&](const crtk_msgs::msg::OperatingState& msg) {
        std::lock_guard<std::mutex> lock(mutex);
        state = msg;
        have_state = true;
      });
  auto command = node_->create_publisher<crtk_msgs::msg::StringStamped>(
      "/PSM1/state_command", endoscan::core::QosProfile::default_profile());
  auto servo = node_->create_publisher<geometry_msgs::msg::PoseStamped>(
      "/PSM1/servo_cp", endoscan::core::QosProfile::command());
  node_->start();
  auto current = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return have_state ? state.state() + (state.is_homed() ? "+homed" : "") : std::string();
  };
  ASSERT_TRUE(endoscan::test::wait_until([&] { return current() == "DISABLED"; }, kStartS))
      << sim_->output();
  ASSERT_TRUE(endoscan::test::wait_until([&] { return command->matched_count() > 0; }, 10.0));
  crtk_msgs::msg::StringStamped home;
  home.string("home");
  command->publish(home);
  ASSERT_TRUE(endoscan::test::wait_until([&] { return current() == "ENABLED+homed"; }, 30.0))
      << current() << "\n" << sim_->output();
  geometry_msgs::msg::PoseStamped nan_pose;
  nan_pose.header().frame_id("PSM1_base");
  nan_pose.pose().position().x(std::nan(""));
  nan_pose.pose().orientation().w(1.0);
  servo->publish(nan_pose);
  EXPECT_TRUE(endoscan::test::wait_until([&] { return current().rfind("FAULT", 0) == 0; }, 10.0))
      << current();
}

TEST_F(Sim, FrameServerStreamsEndomicroscopeFramesAtRate) {
  const int port = frame_server_port();
  ASSERT_GT(port, 0) << sim_->output();
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  timeval timeout{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  endoscan::sim::FrameDecoder decoder;
  int frames = 0;
  std::int64_t first_ns = 0, last_ns = 0;
  std::vector<char> buffer(1 << 16);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (frames < 40 && std::chrono::steady_clock::now() < deadline) {
    const ssize_t got = recv(fd, buffer.data(), buffer.size(), 0);
    if (got <= 0) continue;
    decoder.feed(buffer.data(), static_cast<std::size_t>(got));
    while (auto item = decoder.pop()) {
      ASSERT_TRUE(item->frame.has_value()) << "decoder error on a valid stream";
      EXPECT_EQ(item->frame->header.width, 300U);
      EXPECT_EQ(item->frame->header.height, 300U);
      if (frames == 0) first_ns = item->frame->header.timestamp_ns;
      last_ns = item->frame->header.timestamp_ns;
      ++frames;
    }
  }
  close(fd);
  ASSERT_GE(frames, 40) << sim_->output();
  // Stamps are simulation time: 39 intervals of 12.5 ms at 80 Hz.
  EXPECT_NEAR(static_cast<double>(last_ns - first_ns) * 1e-9, (frames - 1) / 80.0, 0.02);
}

TEST_F(Sim, NothingButEvaluationSubscribesToGroundTruth) {
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] { return graph_.topics().count("/sim/truth/probe_tip") == 1; }, kStartS))
      << sim_->output();
  for (const auto& [topic, types] : graph_.topics()) {
    if (topic.rfind("/sim/truth/", 0) != 0) continue;
    for (const auto& endpoint : graph_.endpoints(topic)) {
      EXPECT_TRUE(endpoint.is_publisher) << "something subscribes to " << topic;
    }
  }
}

}  // namespace
