// pcle_bridge as the user runs it: the simulator's frame server over TCP on one side, the
// /pcle/image topic on the other, and the simulator killed and restarted underneath it.
#include "child_process.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <thread>

namespace {

using endoscan::test::ChildProcess;
using endoscan::test::wait_until;
constexpr double kStartS = 30.0;

// What arrived on /pcle/image; stamps are checked per sim run (a restarted sim restarts its clock).
struct Received {
  std::mutex mutex;
  std::uint64_t frames = 0;
  std::uint64_t bad_format = 0;
  std::uint64_t stamp_regressions = 0;
  std::int64_t last_stamp_ns = -1;

  void add(const sensor_msgs::msg::Image& msg) {
    std::lock_guard<std::mutex> lock(mutex);
    ++frames;
    if (msg.encoding() != "mono8" || msg.width() != 300 || msg.height() != 300 || msg.step() != 300 ||
        msg.data().size() != 90000 || msg.header().frame_id() != "pcle") {
      ++bad_format;
    }
    const std::int64_t stamp_ns = endoscan::core::from_time_msg(msg.header().stamp());
    if (stamp_ns <= last_stamp_ns) ++stamp_regressions;
    last_stamp_ns = stamp_ns;
  }
  std::uint64_t count() {
    std::lock_guard<std::mutex> lock(mutex);
    return frames;
  }
  std::pair<std::uint64_t, std::int64_t> count_and_stamp() {
    std::lock_guard<std::mutex> lock(mutex);
    return {frames, last_stamp_ns};
  }
  void new_run() {
    std::lock_guard<std::mutex> lock(mutex);
    last_stamp_ns = -1;
  }
};

class PcleBridge : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = endoscan::test::random_domain_id();
    start_sim(0);
    port_ = frame_server_port();
    ASSERT_GT(port_, 0) << sim_->output();
    bridge_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{ENDOSCAN_EXE, "run", "pcle_bridge", "-p", "port:=" + std::to_string(port_), "-p",
                                 "stats_period_s:=1.0", "-p", "reconnect_max_s:=0.5"},
        environment());
    endoscan::core::ContextOptions options;
    options.domain_id = domain_;
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "pcle_bridge_test", endoscan::core::Params());
    image_sub_ = node_->create_subscription<sensor_msgs::msg::Image>(
        "/pcle/image", endoscan::core::QosProfile::sensor_data(),
        [this](const sensor_msgs::msg::Image& msg) { received_.add(msg); });
    node_->start();
  }
  void TearDown() override {
    if (node_) node_->stop();
  }
  std::map<std::string, std::string> environment() const {
    return {{"ROS_DOMAIN_ID", std::to_string(domain_)}, {"ROS_LOCALHOST_ONLY", "1"}};
  }
  void start_sim(int port) {
    sim_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{ENDOSCAN_EXE, "sim", "--scenario",
                                 std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml", "-p",
                                 "pcle.port:=" + std::to_string(port)},
        environment());
  }
  // The port the simulator logs ("frame server on 127.0.0.1:PORT"), or -1.
  int frame_server_port() {
    const std::string marker = "frame server on 127.0.0.1:";
    wait_until([&] { return sim_->output().find(marker) != std::string::npos; }, kStartS);
    const std::string output = sim_->output();
    const auto at = output.find(marker);
    return at == std::string::npos ? -1 : std::atoi(output.c_str() + at + marker.size());
  }
  // Frames per second of the sim's own clock (the frames' stamps) over about `seconds` of wall
  // time: a sim slowed by a loaded machine or a sanitizer serves fewer frames per wall second,
  // but every one of its 80 a simulated second should still come through the bridge.
  double measure_rate_hz(double seconds) {
    const auto [frames_before, stamp_before_ns] = received_.count_and_stamp();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    const auto [frames_after, stamp_after_ns] = received_.count_and_stamp();
    if (stamp_after_ns <= stamp_before_ns) return 0.0;
    return static_cast<double>(frames_after - frames_before) / (static_cast<double>(stamp_after_ns - stamp_before_ns) * 1e-9);
  }
  std::string outputs() const { return "--- sim:\n" + sim_->output() + "\n--- bridge:\n" + bridge_->output(); }

  int domain_ = 0;
  int port_ = -1;
  std::unique_ptr<ChildProcess> sim_, bridge_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  Received received_;
  std::shared_ptr<endoscan::core::Subscription<sensor_msgs::msg::Image>> image_sub_;
};

TEST_F(PcleBridge, PublishesTheSimsFramesAtTheSourceRate) {
  ASSERT_TRUE(wait_until([&] { return received_.count() >= 10; }, kStartS)) << outputs();
  const double rate_hz = measure_rate_hz(3.0);
  // 80 Hz of sim time; the server may drop frames for a client that a loaded machine slows.
  EXPECT_GT(rate_hz, 60.0) << outputs();
  EXPECT_LT(rate_hz, 81.0);
  std::lock_guard<std::mutex> lock(received_.mutex);
  EXPECT_EQ(received_.bad_format, 0U) << "not mono8 300x300 with frame_id pcle";
  EXPECT_EQ(received_.stamp_regressions, 0U) << "stamps must increase";
}

TEST_F(PcleBridge, SurvivesTheSimGoingAwayAndResumesWhenItIsBack) {
  ASSERT_TRUE(wait_until([&] { return received_.count() >= 10; }, kStartS)) << outputs();
  EXPECT_EQ(sim_->stop(5.0), 0) << sim_->output();
  ASSERT_TRUE(wait_until([&] { return bridge_->output().find("lost the frame server") != std::string::npos; }, 10.0))
      << outputs();
  EXPECT_NE(bridge_->output().find("is the endomicroscope's frame server / the sim running on 127.0.0.1:" +
                                   std::to_string(port_)),
            std::string::npos)
      << "the warning must say what to check";
  std::this_thread::sleep_for(std::chrono::seconds(1));  // a few failed attempts, with backoff
  EXPECT_TRUE(bridge_->running()) << bridge_->output();
  const std::uint64_t before = received_.count();
  received_.new_run();
  start_sim(port_);
  ASSERT_EQ(frame_server_port(), port_) << "the restarted sim could not take the same port\n" << sim_->output();
  ASSERT_TRUE(wait_until([&] { return received_.count() >= before + 40; }, kStartS)) << outputs();
  EXPECT_TRUE(bridge_->running());
  {
    std::lock_guard<std::mutex> lock(received_.mutex);
    EXPECT_EQ(received_.bad_format, 0U);
    EXPECT_EQ(received_.stamp_regressions, 0U);
  }
  EXPECT_EQ(bridge_->stop(5.0), 0) << bridge_->output();
}

}  // namespace
