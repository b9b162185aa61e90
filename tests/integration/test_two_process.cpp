// Topic-level tests across two processes, over each transport: a real component in a child
// process talks to this test process, and a 1.24 MB camera frame makes a round trip.
#include "child_process.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <optional>

namespace {

using endoscan::core::TransportKind;
using endoscan::test::ChildProcess;

constexpr double kTimeoutS = 20.0;

struct TransportCase {
  const char* name;  ///< value of ENDOSCAN_TRANSPORT
  TransportKind kind;
};

// Names the case in test output instead of dumping its bytes.
void PrintTo(const TransportCase& transport, std::ostream* out) { *out << transport.name; }

class TwoProcess : public ::testing::TestWithParam<TransportCase> {
 protected:
  void SetUp() override {
    domain_id_ = endoscan::test::random_domain_id();
    endoscan::core::ContextOptions options;
    options.domain_id = domain_id_;
    options.participant_name = "two_process_test";
    options.transport.kind = GetParam().kind;
    options.transport.localhost_only = true;
    const auto status = endoscan::core::Context::create(options, &context_);
    ASSERT_TRUE(status.is_ok()) << status.message();
    node_ = std::make_unique<endoscan::core::Node>(*context_, "test", endoscan::core::Params());
  }
  void TearDown() override {
    if (node_) node_->stop();
  }
  std::map<std::string, std::string> child_environment() const {
    return {{"ROS_DOMAIN_ID", std::to_string(domain_id_)},
            {"ROS_LOCALHOST_ONLY", "1"},
            {"ENDOSCAN_TRANSPORT", GetParam().name}};
  }

  int domain_id_ = 0;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
};

TEST_P(TwoProcess, TalkerComponentInAnotherProcessReachesUs) {
  std::mutex mutex;
  std::vector<std::string> heard;
  // Depth 100: a loaded CI machine may stall this executor for a while; reliable delivery
  // in order is what is tested, not a reader history overflowing.
  auto subscription = node_->create_subscription<std_msgs::msg::String>(
      "/chatter", endoscan::core::QosProfile::default_profile().with_depth(100),
      [&](const std_msgs::msg::String& msg) {
        std::lock_guard<std::mutex> lock(mutex);
        heard.push_back(msg.data());
      });
  node_->start();
  ChildProcess talker({ENDOSCAN_EXE, "run", "talker", "-p", "rate_hz:=50", "-p", "text:=ping"},
                      child_environment());
  const bool enough = endoscan::test::wait_until([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return heard.size() >= 5;
  }, kTimeoutS);
  ASSERT_TRUE(enough) << talker.output();
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(heard.front().rfind("ping ", 0), 0U) << heard.front();
  // Consecutive numbers: reliable, in order, nothing lost.
  const int first = std::stoi(heard[0].substr(5));
  for (std::size_t i = 1; i < heard.size(); ++i) {
    EXPECT_EQ(std::stoi(heard[i].substr(5)), first + static_cast<int>(i));
  }
}

sensor_msgs::msg::Image camera_frame(std::uint32_t sequence) {
  sensor_msgs::msg::Image image;
  image.header().frame_id("camera");
  image.header().stamp().sec(static_cast<std::int32_t>(sequence));
  image.height(576);
  image.width(720);
  image.encoding("bgr8");
  image.step(720 * 3);
  image.data().resize(std::size_t{720} * 576 * 3);
  for (std::size_t i = 0; i < image.data().size(); ++i) {
    image.data()[i] = static_cast<std::uint8_t>((i * 31U + sequence) & 0xFFU);
  }
  return image;
}

TEST_P(TwoProcess, CameraFrameRoundTripsThroughAnotherProcessIntact) {
  std::mutex mutex;
  std::optional<sensor_msgs::msg::Image> echoed;
  auto subscription = node_->create_subscription<sensor_msgs::msg::Image>(
      "/relay/out", endoscan::core::QosProfile::default_profile(),
      [&](const sensor_msgs::msg::Image& image) {
        std::lock_guard<std::mutex> lock(mutex);
        echoed = image;
      });
  auto publisher = node_->create_publisher<sensor_msgs::msg::Image>(
      "/relay/in", endoscan::core::QosProfile::default_profile());
  node_->start();
  ChildProcess relay({WIRE_PEER_EXE, "/relay/in", "/relay/out"}, child_environment());
  const auto frame = camera_frame(7);
  const bool back = endoscan::test::wait_until([&] {
    publisher->publish(frame);
    std::this_thread::sleep_for(std::chrono::milliseconds(40));
    std::lock_guard<std::mutex> lock(mutex);
    return echoed.has_value();
  }, kTimeoutS);
  ASSERT_TRUE(back) << relay.output();
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(echoed->width(), 720U);
  EXPECT_EQ(echoed->height(), 576U);
  EXPECT_EQ(echoed->encoding(), "bgr8");
  EXPECT_EQ(echoed->header().stamp().sec(), 7);
  EXPECT_TRUE(echoed->data() == frame.data()) << "pixels differ after the round trip";
}

INSTANTIATE_TEST_SUITE_P(Transports, TwoProcess,
                         ::testing::Values(TransportCase{"shm", TransportKind::kShm},
                                           TransportCase{"udp", TransportKind::kUdp},
                                           TransportCase{"shm+udp", TransportKind::kShmAndUdp}),
                         [](const auto& info) {
                           std::string name = info.param.name;
                           return name == "shm+udp" ? std::string("default") : name;
                         });

}  // namespace
