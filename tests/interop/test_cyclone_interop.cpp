// ROS 2 wire compatibility, proven against an implementation we did not write: Cyclone DDS
// (ROS 2's default RMW) exchanges PoseStamped and Image samples with our node layer on
// rt/ topics, every field intact, in both directions.
#include "child_process.hpp"
#include "interop_samples.h"
#include "pose_checks.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <optional>

namespace {

using endoscan::test::ChildProcess;

constexpr double kDiscoveryTimeoutS = 20.0;

std::unique_ptr<endoscan::core::Context> make_context(int domain_id) {
  endoscan::core::ContextOptions options;
  options.domain_id = domain_id;
  options.participant_name = "interop_test";
  options.transport.localhost_only = true;
  std::unique_ptr<endoscan::core::Context> context;
  const auto status = endoscan::core::Context::create(options, &context);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return context;
}

geometry_msgs::msg::PoseStamped expected_pose(const char* frame_id) {
  geometry_msgs::msg::PoseStamped pose;
  pose.header().stamp().sec(INTEROP_STAMP_SEC);
  pose.header().stamp().nanosec(INTEROP_STAMP_NANOSEC);
  pose.header().frame_id(frame_id);
  pose.pose().position().x(INTEROP_POSITION_X);
  pose.pose().position().y(INTEROP_POSITION_Y);
  pose.pose().position().z(INTEROP_POSITION_Z);
  pose.pose().orientation().x(INTEROP_ORIENTATION_X);
  pose.pose().orientation().y(INTEROP_ORIENTATION_Y);
  pose.pose().orientation().z(INTEROP_ORIENTATION_Z);
  pose.pose().orientation().w(INTEROP_ORIENTATION_W);
  return pose;
}

sensor_msgs::msg::Image expected_image(const char* frame_id) {
  sensor_msgs::msg::Image image;
  image.header().stamp().sec(INTEROP_STAMP_SEC);
  image.header().stamp().nanosec(INTEROP_STAMP_NANOSEC);
  image.header().frame_id(frame_id);
  image.height(INTEROP_IMAGE_HEIGHT);
  image.width(INTEROP_IMAGE_WIDTH);
  image.encoding(INTEROP_IMAGE_ENCODING);
  image.is_bigendian(INTEROP_IMAGE_IS_BIGENDIAN);
  image.step(INTEROP_IMAGE_STEP);
  image.data().resize(INTEROP_IMAGE_SIZE);
  for (std::size_t i = 0; i < INTEROP_IMAGE_SIZE; ++i) image.data()[i] = interop_image_pixel(i);
  return image;
}

std::vector<std::string> peer_command(const char* mode, int domain_id, const char* duration_flag,
                                      int duration_ms) {
  return {CYCLONE_PEER, mode, "--domain", std::to_string(domain_id), duration_flag,
          std::to_string(duration_ms)};
}

TEST(CycloneInterop, CycloneReceivesOurPoseAndImageIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_sender", endoscan::core::Params());
  auto pose_pub = node.create_publisher<geometry_msgs::msg::PoseStamped>(
      "/interop/from_fastdds/pose", endoscan::core::QosProfile::default_profile());
  auto image_pub = node.create_publisher<sensor_msgs::msg::Image>(
      "/interop/from_fastdds/image", endoscan::core::QosProfile::default_profile());
  ChildProcess peer(peer_command("recv", domain_id, "--timeout-ms",
                                 static_cast<int>(kDiscoveryTimeoutS * 1000)));
  const auto pose = expected_pose(INTEROP_FRAME_ID_FASTDDS);
  const auto image = expected_image(INTEROP_FRAME_ID_FASTDDS);
  endoscan::test::wait_until([&] {
    pose_pub->publish(pose);
    image_pub->publish(image);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return !peer.running();
  }, kDiscoveryTimeoutS + 5.0);
  const int exit_code = peer.wait(1.0);
  EXPECT_EQ(exit_code, 0) << peer.output();
  EXPECT_NE(peer.output().find("OK pose"), std::string::npos) << peer.output();
  EXPECT_NE(peer.output().find("OK image"), std::string::npos) << peer.output();
}

void expect_pose_intact(const geometry_msgs::msg::PoseStamped& got) {
  endoscan::test::expect_same_pose(got, expected_pose(INTEROP_FRAME_ID_CYCLONE));
}

void expect_image_intact(const sensor_msgs::msg::Image& got) {
  const auto want = expected_image(INTEROP_FRAME_ID_CYCLONE);
  EXPECT_EQ(got.header().stamp().sec(), want.header().stamp().sec());
  EXPECT_EQ(got.header().stamp().nanosec(), want.header().stamp().nanosec());
  EXPECT_EQ(got.header().frame_id(), want.header().frame_id());
  EXPECT_EQ(got.height(), want.height());
  EXPECT_EQ(got.width(), want.width());
  EXPECT_EQ(got.encoding(), want.encoding());
  EXPECT_EQ(got.is_bigendian(), want.is_bigendian());
  EXPECT_EQ(got.step(), want.step());
  EXPECT_TRUE(got.data() == want.data()) << "image pixels differ";
}

TEST(CycloneInterop, WeReceiveCyclonePoseAndImageIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_receiver", endoscan::core::Params());
  std::mutex mutex;
  std::optional<geometry_msgs::msg::PoseStamped> pose;
  std::optional<sensor_msgs::msg::Image> image;
  auto pose_sub = node.create_subscription<geometry_msgs::msg::PoseStamped>(
      "/interop/from_cyclone/pose", endoscan::core::QosProfile::default_profile(),
      [&](const geometry_msgs::msg::PoseStamped& msg) {
        std::lock_guard<std::mutex> lock(mutex);
        pose = msg;
      });
  auto image_sub = node.create_subscription<sensor_msgs::msg::Image>(
      "/interop/from_cyclone/image", endoscan::core::QosProfile::default_profile(),
      [&](const sensor_msgs::msg::Image& msg) {
        std::lock_guard<std::mutex> lock(mutex);
        image = msg;
      });
  node.start();
  ChildProcess peer(peer_command("send", domain_id, "--duration-ms",
                                 static_cast<int>(kDiscoveryTimeoutS * 1000)));
  const bool received = endoscan::test::wait_until([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return pose.has_value() && image.has_value();
  }, kDiscoveryTimeoutS);
  node.stop();
  ASSERT_TRUE(received) << "pose " << pose.has_value() << ", image " << image.has_value()
                        << "\npeer output:\n" << peer.output();
  expect_pose_intact(*pose);
  expect_image_intact(*image);
}

}  // namespace
