// ROS 2 wire compatibility, proven against an implementation we did not write: Cyclone DDS
// (ROS 2's default RMW) exchanges PoseStamped, Image, MosaicShift, MosaicInfo and the six
// autonomous-scan messages with our node layer on rt/ topics, every field intact, in both
// directions.
#include "child_process.hpp"
#include "interop_samples.h"
#include "pose_checks.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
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

// The scan messages (--messages scan); values and the reason for them in interop_samples.h.
endoscan_msgs::msg::ScanRequest expected_request(const char* frame_id) {
  endoscan_msgs::msg::ScanRequest request;
  fill_header(request.header(), frame_id);
  request.region_id(INTEROP_SCAN_REGION_ID);
  request.target_mode(INTEROP_REQUEST_TARGET_MODE);
  request.target_u_px(INTEROP_REQUEST_TARGET_U_PX);
  request.target_v_px(INTEROP_REQUEST_TARGET_V_PX);
  request.target_point().x(INTEROP_REQUEST_TARGET_X);
  request.target_point().y(INTEROP_REQUEST_TARGET_Y);
  request.target_point().z(INTEROP_REQUEST_TARGET_Z);
  request.pattern(INTEROP_REQUEST_PATTERN);
  request.width_mm(INTEROP_REQUEST_WIDTH_MM);
  request.line_spacing_um(INTEROP_REQUEST_LINE_SPACING_UM);
  request.point_spacing_um(INTEROP_REQUEST_POINT_SPACING_UM);
  request.speed_mm_s(INTEROP_REQUEST_SPEED_MM_S);
  request.command(INTEROP_REQUEST_COMMAND);
  return request;
}

endoscan_msgs::msg::ScanStatus expected_status(const char* frame_id) {
  endoscan_msgs::msg::ScanStatus status;
  fill_header(status.header(), frame_id);
  status.state(INTEROP_STATUS_STATE);
  status.region_id(INTEROP_SCAN_REGION_ID);
  status.waypoint_index(INTEROP_STATUS_WAYPOINT_INDEX);
  status.waypoint_count(INTEROP_STATUS_WAYPOINT_COUNT);
  status.progress_fraction(INTEROP_STATUS_PROGRESS_FRACTION);
  status.coverage_fraction(INTEROP_STATUS_COVERAGE_FRACTION);
  status.in_contact(INTEROP_STATUS_IN_CONTACT);
  status.message(INTEROP_STATUS_MESSAGE);
  return status;
}

endoscan_msgs::msg::SafetyStop expected_stop(const char* frame_id) {
  endoscan_msgs::msg::SafetyStop stop;
  fill_header(stop.header(), frame_id);
  stop.active(INTEROP_STOP_ACTIVE);
  stop.source(INTEROP_STOP_SOURCE);
  stop.reason(INTEROP_STOP_REASON);
  return stop;
}

geometry_msgs::msg::PoseWithCovarianceStamped expected_probe_pose(const char* frame_id) {
  geometry_msgs::msg::PoseWithCovarianceStamped probe;
  fill_header(probe.header(), frame_id);
  auto& pose = probe.pose().pose();
  pose.position().x(INTEROP_PROBE_POSITION_X);
  pose.position().y(INTEROP_PROBE_POSITION_Y);
  pose.position().z(INTEROP_PROBE_POSITION_Z);
  pose.orientation().x(INTEROP_PROBE_ORIENTATION_X);
  pose.orientation().y(INTEROP_PROBE_ORIENTATION_Y);
  pose.orientation().z(INTEROP_PROBE_ORIENTATION_Z);
  pose.orientation().w(INTEROP_PROBE_ORIENTATION_W);
  for (std::size_t i = 0; i < INTEROP_COVARIANCE_SIZE; ++i) probe.pose().covariance()[i] = interop_covariance(i);
  return probe;
}

geometry_msgs::msg::PoseStamped expected_path_pose(const interop_path_pose& want) {
  geometry_msgs::msg::PoseStamped pose;
  pose.header().stamp().sec(want.sec);
  pose.header().stamp().nanosec(want.nanosec);
  pose.header().frame_id(want.frame_id);
  pose.pose().position().x(want.position[0]);
  pose.pose().position().y(want.position[1]);
  pose.pose().position().z(want.position[2]);
  pose.pose().orientation().x(want.orientation[0]);
  pose.pose().orientation().y(want.orientation[1]);
  pose.pose().orientation().z(want.orientation[2]);
  pose.pose().orientation().w(want.orientation[3]);
  return pose;
}

nav_msgs::msg::Path expected_trajectory(const char* frame_id) {
  nav_msgs::msg::Path path;
  fill_header(path.header(), frame_id);
  for (const auto& pose : INTEROP_PATH_POSES) path.poses().push_back(expected_path_pose(pose));
  return path;
}

crtk_msgs::msg::StringStamped expected_servo_status(const char* frame_id) {
  crtk_msgs::msg::StringStamped status;
  fill_header(status.header(), frame_id);
  status.string(INTEROP_SERVO_STATUS_STRING);
  return status;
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

// Exact comparison of doubles on purpose: CDR carries the IEEE-754 bits unchanged.
void expect_request_intact(const endoscan_msgs::msg::ScanRequest& got) {
  const auto want = expected_request(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  EXPECT_EQ(got.region_id(), want.region_id());
  EXPECT_EQ(got.target_mode(), want.target_mode());
  EXPECT_EQ(got.target_u_px(), want.target_u_px());
  EXPECT_EQ(got.target_v_px(), want.target_v_px());
  EXPECT_EQ(got.target_point().x(), want.target_point().x());
  EXPECT_EQ(got.target_point().y(), want.target_point().y());
  EXPECT_EQ(got.target_point().z(), want.target_point().z());
  EXPECT_EQ(got.pattern(), want.pattern());
  EXPECT_EQ(got.width_mm(), want.width_mm());
  EXPECT_EQ(got.line_spacing_um(), want.line_spacing_um());
  EXPECT_EQ(got.point_spacing_um(), want.point_spacing_um());
  EXPECT_EQ(got.speed_mm_s(), want.speed_mm_s());
  EXPECT_EQ(got.command(), want.command());
}

void expect_status_intact(const endoscan_msgs::msg::ScanStatus& got) {
  const auto want = expected_status(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  EXPECT_EQ(got.state(), want.state());
  EXPECT_EQ(got.region_id(), want.region_id());
  EXPECT_EQ(got.waypoint_index(), want.waypoint_index());
  EXPECT_EQ(got.waypoint_count(), want.waypoint_count());
  EXPECT_EQ(got.progress_fraction(), want.progress_fraction());
  EXPECT_EQ(got.coverage_fraction(), want.coverage_fraction());
  EXPECT_EQ(got.in_contact(), want.in_contact());
  EXPECT_EQ(got.message(), want.message());
}

void expect_stop_intact(const endoscan_msgs::msg::SafetyStop& got) {
  const auto want = expected_stop(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  EXPECT_EQ(got.active(), want.active());
  EXPECT_EQ(got.source(), want.source());
  EXPECT_EQ(got.reason(), want.reason());
}

void expect_probe_pose_intact(const geometry_msgs::msg::PoseWithCovarianceStamped& got) {
  const auto want = expected_probe_pose(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  expect_same_pose_fields(got.pose().pose(), want.pose().pose());
  for (std::size_t i = 0; i < INTEROP_COVARIANCE_SIZE; ++i)
    EXPECT_EQ(got.pose().covariance()[i], want.pose().covariance()[i]) << "covariance[" << i << "]";
}

void expect_trajectory_intact(const nav_msgs::msg::Path& got) {
  const auto want = expected_trajectory(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  ASSERT_EQ(got.poses().size(), want.poses().size());
  for (std::size_t i = 0; i < want.poses().size(); ++i) {
    SCOPED_TRACE("poses[" + std::to_string(i) + "]");
    endoscan::test::expect_same_pose(got.poses()[i], want.poses()[i]);
  }
}

void expect_servo_status_intact(const crtk_msgs::msg::StringStamped& got) {
  const auto want = expected_servo_status(INTEROP_FRAME_ID_CYCLONE);
  expect_same_header(got.header(), want.header());
  EXPECT_EQ(got.string(), want.string());
}

// ------------------------------------------------------------------ peer process

// messages: the peer's --messages set, "pose-image", "mosaic" or "scan".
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
    EXPECT_NE(peer.output().find(std::string("OK ") + label + "\n"), std::string::npos) << peer.output();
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

// Keeps only messages from the peer (header.frame_id "cyclone"): the mosaic and scan topics have
// their real names, and a random domain can collide with another test or simulation on this
// host. A peer message with a corrupted header is dropped too, so it still fails (timeout).
template <class Msg>
std::shared_ptr<endoscan::core::Subscription<Msg>> subscribe(endoscan::core::Node& node, const std::string& topic,
                                                             LastMessage<Msg>& last,
                                                             const QosProfile& qos = QosProfile::default_profile()) {
  return node.create_subscription<Msg>(topic, qos, [&last](const Msg& msg) {
    if (msg.header().frame_id() == INTEROP_FRAME_ID_CYCLONE) last.store(msg);
  });
}

// Runs "cyclone_peer send" until every subscription has a message (`have_all`) or the timeout.
bool receive_from_peer(int domain_id, const char* messages, endoscan::core::Node& node,
                       const std::function<bool()>& have_all, std::string* peer_output) {
  node.start();
  ChildProcess peer(peer_command("send", domain_id, "--duration-ms",
                                 static_cast<int>(kDiscoveryTimeoutS * 1000), messages));
  const bool received = endoscan::test::wait_until(have_all, kDiscoveryTimeoutS);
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

// The scan messages with their QoS (ARCHITECTURE.md 5). /safety/stop and /scan/trajectory are
// transient local and published once, before the peer exists: the peer can only get them from
// our writers' durable history, so this also checks that durability interoperates.
TEST(CycloneInterop, CycloneReceivesOurScanMessagesIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_sender", endoscan::core::Params());
  const auto reliable = QosProfile::default_profile();
  auto request_pub = node.create_publisher<endoscan_msgs::msg::ScanRequest>("/scan/request", reliable);
  auto status_pub = node.create_publisher<endoscan_msgs::msg::ScanStatus>("/scan/status", reliable);
  auto stop_pub = node.create_publisher<endoscan_msgs::msg::SafetyStop>("/safety/stop", QosProfile::latched());
  auto probe_pub = node.create_publisher<geometry_msgs::msg::PoseWithCovarianceStamped>("/probe/pose", reliable);
  auto path_pub = node.create_publisher<nav_msgs::msg::Path>("/scan/trajectory", QosProfile::latched());
  auto servo_pub = node.create_publisher<crtk_msgs::msg::StringStamped>("/servo/status", reliable);
  stop_pub->publish(expected_stop(INTEROP_FRAME_ID_FASTDDS));
  path_pub->publish(expected_trajectory(INTEROP_FRAME_ID_FASTDDS));
  const auto request = expected_request(INTEROP_FRAME_ID_FASTDDS);
  const auto status = expected_status(INTEROP_FRAME_ID_FASTDDS);
  const auto probe = expected_probe_pose(INTEROP_FRAME_ID_FASTDDS);
  const auto servo = expected_servo_status(INTEROP_FRAME_ID_FASTDDS);
  expect_peer_receives_intact(domain_id, "scan", [&] {
    request_pub->publish(request);
    status_pub->publish(status);
    probe_pub->publish(probe);
    servo_pub->publish(servo);
  }, {"scan_request", "scan_status", "safety_stop", "probe_pose", "trajectory", "servo_status"});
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
  const auto have_all = [&] { return pose.get().has_value() && image.get().has_value(); };
  ASSERT_TRUE(receive_from_peer(domain_id, "pose-image", node, have_all, &peer_output))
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
  const auto have_all = [&] { return shift.get().has_value() && info.get().has_value(); };
  ASSERT_TRUE(receive_from_peer(domain_id, "mosaic", node, have_all, &peer_output))
      << "shift " << shift.get().has_value() << ", info " << info.get().has_value()
      << "\npeer output:\n" << peer_output;
  expect_shift_intact(*shift.get());
  expect_info_intact(*info.get());
}

// The peer writes /safety/stop and /scan/trajectory once, at its start, before discovery: our
// transient-local readers get them from Cyclone's durable history.
TEST(CycloneInterop, WeReceiveCycloneScanMessagesIntact) {
  const int domain_id = endoscan::test::random_domain_id();
  auto context = make_context(domain_id);
  ASSERT_TRUE(context);
  endoscan::core::Node node(*context, "interop_receiver", endoscan::core::Params());
  LastMessage<endoscan_msgs::msg::ScanRequest> request;
  LastMessage<endoscan_msgs::msg::ScanStatus> status;
  LastMessage<endoscan_msgs::msg::SafetyStop> stop;
  LastMessage<geometry_msgs::msg::PoseWithCovarianceStamped> probe;
  LastMessage<nav_msgs::msg::Path> path;
  LastMessage<crtk_msgs::msg::StringStamped> servo;
  auto request_sub = subscribe(node, "/scan/request", request);
  auto status_sub = subscribe(node, "/scan/status", status);
  auto stop_sub = subscribe(node, "/safety/stop", stop, QosProfile::latched());
  auto probe_sub = subscribe(node, "/probe/pose", probe);
  auto path_sub = subscribe(node, "/scan/trajectory", path, QosProfile::latched());
  auto servo_sub = subscribe(node, "/servo/status", servo);
  const auto have = [&] {
    return std::vector<bool>{request.get().has_value(), status.get().has_value(), stop.get().has_value(),
                             probe.get().has_value(), path.get().has_value(), servo.get().has_value()};
  };
  const auto have_all = [&] { return have() == std::vector<bool>(6, true); };
  std::string peer_output;
  ASSERT_TRUE(receive_from_peer(domain_id, "scan", node, have_all, &peer_output))
      << "received (request status stop probe_pose trajectory servo_status): " << ::testing::PrintToString(have())
      << "\npeer output:\n" << peer_output;
  expect_request_intact(*request.get());
  expect_status_intact(*status.get());
  expect_stop_intact(*stop.get());
  expect_probe_pose_intact(*probe.get());
  expect_trajectory_intact(*path.get());
  expect_servo_status_intact(*servo.get());
}

}  // namespace
