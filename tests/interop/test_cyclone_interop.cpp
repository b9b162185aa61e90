// ROS 2 wire compatibility, proven against an implementation we did not write: Cyclone DDS
// (ROS 2's default RMW) exchanges PoseStamped, Image, MosaicShift and MosaicInfo samples with
// our node layer on rt/ topics, every field intact, in both directions.
#include "child_process.hpp"
#include "interop_samples.h"
#include "pose_checks.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace {

using endoscan::core::QosProfile;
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

// ------------------------------------------------------------------ expected samples

void fill_header(std_msgs::msg::Header& header, const char* frame_id) {
  header.stamp().sec(INTEROP_STAMP_SEC);
  header.stamp().nanosec(INTEROP_STAMP_NANOSEC);
  header.frame_id(frame_id);
}

geometry_msgs::msg::PoseStamped expected_pose(const char* frame_id) {
  geometry_msgs::msg::PoseStamped pose;
  fill_header(pose.header(), frame_id);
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
  fill_header(image.header(), frame_id);
  image.height(INTEROP_IMAGE_HEIGHT);
  image.width(INTEROP_IMAGE_WIDTH);
  image.encoding(INTEROP_IMAGE_ENCODING);
  image.is_bigendian(INTEROP_IMAGE_IS_BIGENDIAN);
  image.step(INTEROP_IMAGE_STEP);
  image.data().resize(INTEROP_IMAGE_SIZE);
  for (std::size_t i = 0; i < INTEROP_IMAGE_SIZE; ++i) image.data()[i] = interop_image_pixel(i);
  return image;
}

endoscan_msgs::msg::MosaicShift expected_shift(const char* frame_id) {
  endoscan_msgs::msg::MosaicShift shift;
  fill_header(shift.header(), frame_id);
  shift.region_id(INTEROP_REGION_ID);
  shift.frame_sequence(INTEROP_SHIFT_FRAME_SEQUENCE);
  shift.dx_um(INTEROP_SHIFT_DX_UM);
  shift.dy_um(INTEROP_SHIFT_DY_UM);
  shift.x_um(INTEROP_SHIFT_X_UM);
  shift.y_um(INTEROP_SHIFT_Y_UM);
  shift.ncc(INTEROP_SHIFT_NCC);
  shift.valid(INTEROP_SHIFT_VALID);
  shift.drift_corrected(INTEROP_SHIFT_DRIFT_CORRECTED);
  return shift;
}

geometry_msgs::msg::Pose expected_origin_pose() {
  geometry_msgs::msg::Pose pose;
  pose.position().x(INTEROP_INFO_POSITION_X);
  pose.position().y(INTEROP_INFO_POSITION_Y);
  pose.position().z(INTEROP_INFO_POSITION_Z);
  pose.orientation().x(INTEROP_INFO_ORIENTATION_X);
  pose.orientation().y(INTEROP_INFO_ORIENTATION_Y);
  pose.orientation().z(INTEROP_INFO_ORIENTATION_Z);
  pose.orientation().w(INTEROP_INFO_ORIENTATION_W);
  return pose;
}

endoscan_msgs::msg::MosaicInfo expected_info(const char* frame_id) {
  endoscan_msgs::msg::MosaicInfo info;
  fill_header(info.header(), frame_id);
  info.region_id(INTEROP_REGION_ID);
  info.um_per_pixel(INTEROP_INFO_UM_PER_PIXEL);
  info.width_px(INTEROP_INFO_WIDTH_PX);
  info.height_px(INTEROP_INFO_HEIGHT_PX);
  info.origin_x_px(INTEROP_INFO_ORIGIN_X_PX);
  info.origin_y_px(INTEROP_INFO_ORIGIN_Y_PX);
  info.extent_x_um(INTEROP_INFO_EXTENT_X_UM);
  info.extent_y_um(INTEROP_INFO_EXTENT_Y_UM);
  info.frame_count(INTEROP_INFO_FRAME_COUNT);
  info.origin_pose_known(INTEROP_INFO_ORIGIN_POSE_KNOWN);
  info.origin_pose(expected_origin_pose());
  return info;
}

// ------------------------------------------------------------------ field checks

void expect_same_header(const std_msgs::msg::Header& got, const std_msgs::msg::Header& want) {
  EXPECT_EQ(got.stamp().sec(), want.stamp().sec());
  EXPECT_EQ(got.stamp().nanosec(), want.stamp().nanosec());
  EXPECT_EQ(got.frame_id(), want.frame_id());
}

void expect_pose_intact(const geometry_msgs::msg::PoseStamped& got) {
  endoscan::test::expect_same_pose(got, expected_pose(INTEROP_FRAME_ID_CYCLONE));
}

void expect_image_intact(const sensor_msgs::msg::Image& got) {
  const auto want = expected_image(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  EXPECT_EQ(got.height(), want.height());
  EXPECT_EQ(got.width(), want.width());
  EXPECT_EQ(got.encoding(), want.encoding());
  EXPECT_EQ(got.is_bigendian(), want.is_bigendian());
  EXPECT_EQ(got.step(), want.step());
  EXPECT_TRUE(got.data() == want.data()) << "image pixels differ";
}

// Exact comparison of doubles on purpose: CDR carries the IEEE-754 bits unchanged.
void expect_shift_intact(const endoscan_msgs::msg::MosaicShift& got) {
  const auto want = expected_shift(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  EXPECT_EQ(got.region_id(), want.region_id());
  EXPECT_EQ(got.frame_sequence(), want.frame_sequence());
  EXPECT_EQ(got.dx_um(), want.dx_um());
  EXPECT_EQ(got.dy_um(), want.dy_um());
  EXPECT_EQ(got.x_um(), want.x_um());
  EXPECT_EQ(got.y_um(), want.y_um());
  EXPECT_EQ(got.ncc(), want.ncc());
  EXPECT_EQ(got.valid(), want.valid());
  EXPECT_EQ(got.drift_corrected(), want.drift_corrected());
}

void expect_same_pose_fields(const geometry_msgs::msg::Pose& got, const geometry_msgs::msg::Pose& want) {
  EXPECT_EQ(got.position().x(), want.position().x());
  EXPECT_EQ(got.position().y(), want.position().y());
  EXPECT_EQ(got.position().z(), want.position().z());
  EXPECT_EQ(got.orientation().x(), want.orientation().x());
  EXPECT_EQ(got.orientation().y(), want.orientation().y());
  EXPECT_EQ(got.orientation().z(), want.orientation().z());
  EXPECT_EQ(got.orientation().w(), want.orientation().w());
}

void expect_info_intact(const endoscan_msgs::msg::MosaicInfo& got) {
  const auto want = expected_info(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  EXPECT_EQ(got.region_id(), want.region_id());
  EXPECT_EQ(got.um_per_pixel(), want.um_per_pixel());
  EXPECT_EQ(got.width_px(), want.width_px());
  EXPECT_EQ(got.height_px(), want.height_px());
  EXPECT_EQ(got.origin_x_px(), want.origin_x_px());
  EXPECT_EQ(got.origin_y_px(), want.origin_y_px());
  EXPECT_EQ(got.extent_x_um(), want.extent_x_um());
  EXPECT_EQ(got.extent_y_um(), want.extent_y_um());
  EXPECT_EQ(got.frame_count(), want.frame_count());
  EXPECT_EQ(got.origin_pose_known(), want.origin_pose_known());
  expect_same_pose_fields(got.origin_pose(), want.origin_pose());
}

// ------------------------------------------------------------------ peer process

// messages: the peer's --messages set, "pose-image" or "mosaic".
std::vector<std::string> peer_command(const char* mode, int domain_id, const char* duration_flag,
                                      int duration_ms, const char* messages) {
  return {CYCLONE_PEER, mode, "--domain", std::to_string(domain_id), duration_flag,
          std::to_string(duration_ms), "--messages", messages};
}

// Starts "cyclone_peer recv", calls `publish` every 50 ms until the peer exits (it exits
// once it has one sample of every type, or at its timeout), then expects "OK <label>" for
// every label: the peer compared every field.
void expect_peer_receives_intact(int domain_id, const char* messages, const std::function<void()>& publish,
                                 std::initializer_list<const char*> labels) {
  ChildProcess peer(peer_command("recv", domain_id, "--timeout-ms",
                                 static_cast<int>(kDiscoveryTimeoutS * 1000), messages));
  endoscan::test::wait_until([&] {
    publish();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return !peer.running();
  }, kDiscoveryTimeoutS + 5.0);
  const int exit_code = peer.wait(1.0);
  EXPECT_EQ(exit_code, 0) << peer.output();
  for (const char* label : labels)
    EXPECT_NE(peer.output().find(std::string("OK ") + label), std::string::npos) << peer.output();
}

// The newest message of one subscription; the callback runs on the executor thread.
template <class Msg>
class LastMessage {
 public:
  void store(const Msg& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    msg_ = msg;
  }
  std::optional<Msg> get() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return msg_;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<Msg> msg_;
};

template <class Msg>
std::shared_ptr<endoscan::core::Subscription<Msg>> subscribe(endoscan::core::Node& node, const std::string& topic,
                                                             LastMessage<Msg>& last) {
  return node.create_subscription<Msg>(topic, QosProfile::default_profile(),
                                       [&last](const Msg& msg) { last.store(msg); });
}

// Runs "cyclone_peer send" until both subscriptions have a message (or the timeout).
template <class A, class B>
bool receive_from_peer(int domain_id, const char* messages, endoscan::core::Node& node, const LastMessage<A>& a,
                       const LastMessage<B>& b, std::string* peer_output) {
  node.start();
  ChildProcess peer(peer_command("send", domain_id, "--duration-ms",
                                 static_cast<int>(kDiscoveryTimeoutS * 1000), messages));
  const bool received = endoscan::test::wait_until(
      [&] { return a.get().has_value() && b.get().has_value(); }, kDiscoveryTimeoutS);
  node.stop();
  *peer_output = peer.output();
  return received;
}

// ------------------------------------------------------------------ Fast DDS -> Cyclone

TEST(CycloneInterop, CycloneReceivesOurPoseAndImageIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_sender", endoscan::core::Params());
  auto pose_pub = node.create_publisher<geometry_msgs::msg::PoseStamped>(
      "/interop/from_fastdds/pose", QosProfile::default_profile());
  auto image_pub = node.create_publisher<sensor_msgs::msg::Image>(
      "/interop/from_fastdds/image", QosProfile::default_profile());
  const auto pose = expected_pose(INTEROP_FRAME_ID_FASTDDS);
  const auto image = expected_image(INTEROP_FRAME_ID_FASTDDS);
  expect_peer_receives_intact(domain_id, "pose-image", [&] {
    pose_pub->publish(pose);
    image_pub->publish(image);
  }, {"pose", "image"});
}

// /mosaic/shift and /mosaic/info with the mosaicker's QoS (reliable, ARCHITECTURE.md 5).
TEST(CycloneInterop, CycloneReceivesOurMosaicShiftAndInfoIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_sender", endoscan::core::Params());
  auto shift_pub = node.create_publisher<endoscan_msgs::msg::MosaicShift>(
      "/mosaic/shift", QosProfile::default_profile().with_depth(50));
  auto info_pub = node.create_publisher<endoscan_msgs::msg::MosaicInfo>(
      "/mosaic/info", QosProfile::default_profile());
  const auto shift = expected_shift(INTEROP_FRAME_ID_FASTDDS);
  const auto info = expected_info(INTEROP_FRAME_ID_FASTDDS);
  expect_peer_receives_intact(domain_id, "mosaic", [&] {
    shift_pub->publish(shift);
    info_pub->publish(info);
  }, {"shift", "info"});
}

// ------------------------------------------------------------------ Cyclone -> Fast DDS

TEST(CycloneInterop, WeReceiveCyclonePoseAndImageIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_receiver", endoscan::core::Params());
  LastMessage<geometry_msgs::msg::PoseStamped> pose;
  LastMessage<sensor_msgs::msg::Image> image;
  auto pose_sub = subscribe(node, "/interop/from_cyclone/pose", pose);
  auto image_sub = subscribe(node, "/interop/from_cyclone/image", image);
  std::string peer_output;
  ASSERT_TRUE(receive_from_peer(domain_id, "pose-image", node, pose, image, &peer_output))
      << "pose " << pose.get().has_value() << ", image " << image.get().has_value()
      << "\npeer output:\n" << peer_output;
  expect_pose_intact(*pose.get());
  expect_image_intact(*image.get());
}

TEST(CycloneInterop, WeReceiveCycloneMosaicShiftAndInfoIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_receiver", endoscan::core::Params());
  LastMessage<endoscan_msgs::msg::MosaicShift> shift;
  LastMessage<endoscan_msgs::msg::MosaicInfo> info;
  auto shift_sub = subscribe(node, "/mosaic/shift", shift);
  auto info_sub = subscribe(node, "/mosaic/info", info);
  std::string peer_output;
  ASSERT_TRUE(receive_from_peer(domain_id, "mosaic", node, shift, info, &peer_output))
      << "shift " << shift.get().has_value() << ", info " << info.get().has_value()
      << "\npeer output:\n" << peer_output;
  expect_shift_intact(*shift.get());
  expect_info_intact(*info.get());
}

}  // namespace
