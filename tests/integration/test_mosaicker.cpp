// The mosaicker component in-process on a real Node and executor, fed over DDS with pCLE
// frames of known motion (the tissue-paper texture along the spiral, times the sim's fixed
// honeycomb, plus noise): every frame is answered on /mosaic/shift with the right stamp and
// position, /mosaic/info and /mosaic/image describe each other, bad frames are answered with
// valid = false without stopping it, new regions restart the frame, the origin pose is taken
// from /probe/camera_pose and closed regions are saved.
#include "child_process.hpp"
#include "mosaicker_component.hpp"
#include "pcle_sequence.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/sim/fibre_bundle.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace {

using endoscan::test::wait_until;
using Q = endoscan::core::QosProfile;
using endoscan_msgs::msg::MosaicInfo;
using endoscan_msgs::msg::MosaicShift;
using endoscan_msgs::msg::ScanRequest;

constexpr double kUmPerPx = 0.8;                 // 240 um over 300 px
constexpr double kBoundUm = 1.5 * kUmPerPx;      // position error bound per frame
constexpr std::int64_t kFramePeriodNs = 12'500'000;  // 80 Hz
constexpr std::int64_t kStartNs = 1'700'000'000'000'000'000;
constexpr double kWaitS = 20.0;

std::int64_t stamp_of(int index) { return kStartNs + index * kFramePeriodNs; }

sensor_msgs::msg::Image to_msg(const cv::Mat& frame, std::int64_t stamp_ns, const std::string& encoding) {
  sensor_msgs::msg::Image msg;
  msg.header().stamp(endoscan::core::to_time_msg(stamp_ns));
  msg.header().frame_id("pcle");
  msg.encoding(encoding);
  msg.width(static_cast<std::uint32_t>(frame.cols));
  msg.height(static_cast<std::uint32_t>(frame.rows));
  msg.step(static_cast<std::uint32_t>(frame.cols * frame.elemSize()));
  msg.is_bigendian(0);
  const cv::Mat packed = frame.isContinuous() ? frame : frame.clone();
  msg.data().assign(packed.datastart, packed.dataend);
  return msg;
}

/// What the component published, filled on the test node's executor thread.
struct Inbox {
  std::mutex mutex;
  std::map<std::int64_t, MosaicShift> shifts;  ///< by stamp
  std::vector<MosaicInfo> infos;
  std::optional<sensor_msgs::msg::Image> image;

  std::size_t shift_count() {
    std::lock_guard<std::mutex> lock(mutex);
    return shifts.size();
  }
  std::optional<MosaicShift> shift(std::int64_t stamp_ns) {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = shifts.find(stamp_ns);
    return it == shifts.end() ? std::nullopt : std::optional<MosaicShift>(it->second);
  }
  /// The newest info of `region` with at least `frames` frames blended.
  std::optional<MosaicInfo> info(const std::string& region, std::uint64_t frames = 0) {
    std::lock_guard<std::mutex> lock(mutex);
    for (auto it = infos.rbegin(); it != infos.rend(); ++it) {
      if (it->region_id() == region && it->frame_count() >= frames) return *it;
    }
    return std::nullopt;
  }
};

class MosaickerComponent : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cv::Mat texture = endoscan::test::load_tissue_texture(ENDOSCAN_SHARED_DIR);
    if (texture.empty()) return;
    const endoscan::sim::FibreBundle bundle{endoscan::sim::FibreBundleConfig{}};
    maker_ = std::make_unique<endoscan::test::PcleFrameMaker>(texture, bundle.response());
    path_ = endoscan::test::spiral_path();
  }
  static void TearDownTestSuite() { maker_.reset(); }

  void SetUp() override {
    if (!maker_) GTEST_SKIP() << "shared/data/fibre-bundle images not found";
    dir_ = "/tmp/endoscan_mosaicker_" + std::to_string(getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    endoscan::core::ContextOptions options;
    options.domain_id = endoscan::test::random_domain_id();
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "mosaicker_test", endoscan::core::Params());
    image_pub_ = node_->create_publisher<sensor_msgs::msg::Image>("/pcle/image", Q::sensor_data().with_depth(20));
    request_pub_ = node_->create_publisher<ScanRequest>("/scan/request", Q::default_profile());
    status_pub_ = node_->create_publisher<endoscan_msgs::msg::ScanStatus>("/scan/status", Q::default_profile());
    pose_pub_ = node_->create_publisher<geometry_msgs::msg::PoseStamped>("/probe/camera_pose", Q::sensor_data());
    subscribe();
    node_->start();
  }
  void TearDown() override {
    stop_mosaicker();
    if (node_) node_->stop();
    std::filesystem::remove_all(dir_);
  }

  void subscribe() {
    Inbox& in = inbox_;
    shift_sub_ = node_->create_subscription<MosaicShift>("/mosaic/shift", Q::default_profile().with_depth(200),
                                                         [&in](const MosaicShift& m) {
                                                           std::lock_guard<std::mutex> lock(in.mutex);
                                                           in.shifts[endoscan::core::from_time_msg(m.header().stamp())] = m;
                                                         });
    info_sub_ = node_->create_subscription<MosaicInfo>("/mosaic/info", Q::default_profile(), [&in](const MosaicInfo& m) {
      std::lock_guard<std::mutex> lock(in.mutex);
      in.infos.push_back(m);
    });
    mosaic_sub_ = node_->create_subscription<sensor_msgs::msg::Image>(
        "/mosaic/image", Q::sensor_data(), [&in](const sensor_msgs::msg::Image& m) {
          std::lock_guard<std::mutex> lock(in.mutex);
          in.image = m;
        });
  }

  // The component as the host builds it: its own node on the shared context.
  void start_mosaicker(const std::vector<std::pair<std::string, std::string>>& values = {}) {
    endoscan::core::Params params("mosaicker", {});
    params.set("stats_period_s", "1.0", "test");
    for (const auto& [key, value] : values) params.set(key, value, "test");
    mosaicker_node_ = std::make_unique<endoscan::core::Node>(*context_, "mosaicker", params);
    component_ = std::make_unique<endoscan::pcle::MosaickerComponent>(*mosaicker_node_, mosaicker_node_->params());
    mosaicker_node_->params().check_all_declared();
    mosaicker_node_->start();
    ASSERT_TRUE(wait_until([&] {
      return image_pub_->matched_count() > 0 && request_pub_->matched_count() > 0 && pose_pub_->matched_count() > 0 &&
             status_pub_->matched_count() > 0 &&
             shift_sub_->matched_count() > 0 && info_sub_->matched_count() > 0 && mosaic_sub_->matched_count() > 0;
    }, kWaitS));
  }
  void stop_mosaicker() {
    if (mosaicker_node_) mosaicker_node_->stop();
    component_.reset();
    mosaicker_node_.reset();
  }

  static cv::Point2d point(int index) { return path_.at(static_cast<std::size_t>(index)); }

  /// Frames of the spiral path [first, first + count), rendered before sending so that they
  /// go out at 80 Hz; frame i (of the whole test) is stamped stamp_of(i).
  void send_path(int first, int count, int stamp_index) {
    std::vector<sensor_msgs::msg::Image> msgs;
    for (int k = 0; k < count; ++k) {
      const cv::Mat frame = maker_->frame(point(first + k), first + k);
      msgs.push_back(to_msg(frame, stamp_of(stamp_index + k), "mono8"));
    }
    for (const auto& msg : msgs) send(msg);
  }
  void send(const sensor_msgs::msg::Image& msg) {
    image_pub_->publish(msg);
    std::this_thread::sleep_for(std::chrono::nanoseconds(kFramePeriodNs));
  }
  void send_request(std::uint8_t command, const std::string& region) {
    ScanRequest request;
    request.command(command);
    request.region_id(region);
    request_pub_->publish(request);
  }
  void send_status(const std::string& state, const std::string& region) {
    endoscan_msgs::msg::ScanStatus status;
    status.state(state);
    status.region_id(region);
    status_pub_->publish(status);
  }
  bool wait_for_shifts(std::size_t n) { return wait_until([&] { return inbox_.shift_count() >= n; }, kWaitS); }

  /// Frames [stamp_index, stamp_index + count) answered, valid, in `region`, at the path's
  /// positions relative to path[region_first] within kBoundUm; frame_sequence from sequence_0.
  void expect_track(int first, int count, int stamp_index, int region_first, const std::string& region,
                    std::uint64_t sequence_0) {
    const cv::Point2d origin = point(region_first);
    double max_err_um = 0.0;
    for (int k = 0; k < count; ++k) {
      const std::optional<MosaicShift> s = inbox_.shift(stamp_of(stamp_index + k));
      ASSERT_TRUE(s) << "no MosaicShift for frame " << stamp_index + k;
      EXPECT_TRUE(s->valid()) << "frame " << stamp_index + k;
      EXPECT_EQ(s->region_id(), region);
      EXPECT_EQ(s->header().frame_id(), "mosaic_" + region);
      EXPECT_EQ(s->frame_sequence(), sequence_0 + static_cast<std::uint64_t>(k));
      const cv::Point2d truth_um = (point(first + k) - origin) * kUmPerPx;
      const double err_um = std::hypot(s->x_um() - truth_um.x, s->y_um() - truth_um.y);
      EXPECT_LE(err_um, kBoundUm) << "frame " << stamp_index + k << " at (" << s->x_um() << ", " << s->y_um()
                                  << ") um, truth (" << truth_um.x << ", " << truth_um.y << ")";
      max_err_um = std::max(max_err_um, err_um);
    }
    std::printf("[mosaicker] region %s: %d frames, max position error %.3f um (%.3f px)\n", region.c_str(), count,
                max_err_um, max_err_um / kUmPerPx);
  }

  /// The truth's bounding box of path[first, first + count) plus one frame, um.
  cv::Point2d true_extent_um(int first, int count) const {
    cv::Point2d lo = point(first), hi = lo;
    for (int k = 0; k < count; ++k) {
      const cv::Point2d p = point(first + k);
      lo = cv::Point2d(std::min(lo.x, p.x), std::min(lo.y, p.y));
      hi = cv::Point2d(std::max(hi.x, p.x), std::max(hi.y, p.y));
    }
    return (hi - lo + cv::Point2d(endoscan::test::kPcleFramePx, endoscan::test::kPcleFramePx)) * kUmPerPx;
  }

  static std::unique_ptr<endoscan::test::PcleFrameMaker> maker_;
  static endoscan::test::FramePath path_;
  std::string dir_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_, mosaicker_node_;
  std::unique_ptr<endoscan::pcle::MosaickerComponent> component_;
  Inbox inbox_;
  std::shared_ptr<endoscan::core::Publisher<sensor_msgs::msg::Image>> image_pub_;
  std::shared_ptr<endoscan::core::Publisher<ScanRequest>> request_pub_;
  std::shared_ptr<endoscan::core::Publisher<endoscan_msgs::msg::ScanStatus>> status_pub_;
  std::shared_ptr<endoscan::core::Publisher<geometry_msgs::msg::PoseStamped>> pose_pub_;
  std::shared_ptr<endoscan::core::Subscription<MosaicShift>> shift_sub_;
  std::shared_ptr<endoscan::core::Subscription<MosaicInfo>> info_sub_;
  std::shared_ptr<endoscan::core::Subscription<sensor_msgs::msg::Image>> mosaic_sub_;
};
std::unique_ptr<endoscan::test::PcleFrameMaker> MosaickerComponent::maker_;
endoscan::test::FramePath MosaickerComponent::path_;

TEST_F(MosaickerComponent, EveryFrameGetsAShiftAtTheTruePositionAndTheMosaicIsDescribed) {
  start_mosaicker();
  constexpr int kFrames = 150;
  send_path(0, kFrames, 0);
  ASSERT_TRUE(wait_for_shifts(kFrames)) << inbox_.shift_count() << " of " << kFrames << " shifts";
  expect_track(0, kFrames, 0, 0, "region_0", 0);
  ASSERT_TRUE(wait_until([&] { return inbox_.info("region_0", kFrames).has_value(); }, kWaitS));
  const MosaicInfo info = *inbox_.info("region_0", kFrames);
  EXPECT_EQ(info.frame_count(), static_cast<std::uint64_t>(kFrames));
  EXPECT_DOUBLE_EQ(info.um_per_pixel(), kUmPerPx);  // the canvas is below image_max_px: not scaled
  EXPECT_EQ(info.header().frame_id(), "mosaic_region_0");
  EXPECT_EQ(endoscan::core::from_time_msg(info.header().stamp()), stamp_of(kFrames - 1));
  const cv::Point2d extent = true_extent_um(0, kFrames);
  EXPECT_NEAR(info.extent_x_um(), extent.x, 2.0 * kBoundUm);
  EXPECT_NEAR(info.extent_y_um(), extent.y, 2.0 * kBoundUm);
  EXPECT_FALSE(info.origin_pose_known());
  // The canvas holds every frame: at least the extent, in pixels, and the origin inside it.
  EXPECT_GE(info.width_px() * kUmPerPx, info.extent_x_um());
  EXPECT_GE(info.height_px() * kUmPerPx, info.extent_y_um());
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    return inbox_.image && inbox_.image->width() == info.width_px() && inbox_.image->height() == info.height_px();
  }, kWaitS));
  std::lock_guard<std::mutex> lock(inbox_.mutex);
  const sensor_msgs::msg::Image& image = *inbox_.image;
  EXPECT_EQ(image.encoding(), "mono8");
  EXPECT_EQ(image.step(), image.width());
  ASSERT_EQ(image.data().size(), static_cast<std::size_t>(image.width()) * image.height());
  const auto at = [&](double x, double y) {
    return image.data().at(static_cast<std::size_t>(std::lround(y)) * image.width() + static_cast<std::size_t>(std::lround(x)));
  };
  EXPECT_GT(at(info.origin_x_px(), info.origin_y_px()), 20) << "tissue at the first frame's centre";
  EXPECT_EQ(at(0, 0), 0) << "never-visited canvas pixels are 0";
}

TEST_F(MosaickerComponent, BadFramesGetAnInvalidShiftAndTrackingCarriesOn) {
  start_mosaicker({{"image_max_px", "256"}});
  send_path(0, 20, 0);
  const cv::Mat good = maker_->frame(point(20), 20);
  cv::Mat small;
  cv::resize(good, small, cv::Size(200, 200));
  cv::Mat rgb;
  cv::cvtColor(good, rgb, cv::COLOR_GRAY2RGB);
  cv::Mat wide;
  good.convertTo(wide, CV_16U, 257.0);  // mono16 of the full range: >> 8 gives the frame back
  send(to_msg(small, stamp_of(20), "mono8"));
  send(to_msg(rgb, stamp_of(21), "rgb8"));
  send(to_msg(wide, stamp_of(22), "mono16"));
  ASSERT_TRUE(wait_for_shifts(23)) << inbox_.shift_count() << " of 23 shifts";
  const std::optional<MosaicShift> before = inbox_.shift(stamp_of(19));
  ASSERT_TRUE(before);
  for (int i : {20, 21}) {
    const std::optional<MosaicShift> bad = inbox_.shift(stamp_of(i));
    ASSERT_TRUE(bad);
    EXPECT_FALSE(bad->valid()) << "frame " << i;
    EXPECT_EQ(bad->frame_sequence(), static_cast<std::uint64_t>(i));
    EXPECT_EQ(bad->dx_um(), 0.0);
    EXPECT_EQ(bad->x_um(), before->x_um()) << "the position is held";
    EXPECT_EQ(bad->y_um(), before->y_um());
  }
  // The mono16 frame shows path[20]; good frames of path[21...] follow.
  expect_track(20, 1, 22, 0, "region_0", 22);
  send_path(21, 20, 23);
  ASSERT_TRUE(wait_for_shifts(43));
  expect_track(21, 20, 23, 0, "region_0", 23);
  // 41 frames blended; image_max_px 256 halves (at least) the canvas of /mosaic/image.
  ASSERT_TRUE(wait_until([&] { return inbox_.info("region_0", 41).has_value(); }, kWaitS));
  const MosaicInfo info = *inbox_.info("region_0", 41);
  EXPECT_EQ(info.frame_count(), 41U);
  EXPECT_LE(std::max(info.width_px(), info.height_px()), 256U);
  const double factor = info.um_per_pixel() / kUmPerPx;
  EXPECT_GE(factor, 2.0);
  EXPECT_DOUBLE_EQ(factor, std::round(factor)) << "an integer factor";
  EXPECT_GE(info.width_px() * info.um_per_pixel(), info.extent_x_um() - info.um_per_pixel());
}

TEST_F(MosaickerComponent, NewRegionRestartsTheFrameAndSavesTheOldMosaic) {
  start_mosaicker({{"save_dir", dir_}});
  send_path(0, 20, 0);
  ASSERT_TRUE(wait_until([&] { return inbox_.info("region_0", 20).has_value(); }, kWaitS));
  const MosaicInfo closed = *inbox_.info("region_0", 20);
  send_request(endoscan_msgs::msg::ScanRequest_Constants::COMMAND_NEW_REGION, "r2");
  ASSERT_TRUE(wait_until([&] { return inbox_.info("r2").has_value(); }, kWaitS)) << "no /mosaic/info of region r2";
  EXPECT_EQ(inbox_.info("r2")->frame_count(), 0U);
  // Region r2 starts elsewhere on the path: positions are relative to its own first frame.
  send_path(60, 20, 20);
  ASSERT_TRUE(wait_for_shifts(40));
  expect_track(60, 20, 20, 60, "r2", 0);
  EXPECT_EQ(inbox_.shift(stamp_of(20))->x_um(), 0.0);
  EXPECT_EQ(inbox_.shift(stamp_of(20))->y_um(), 0.0);

  const cv::Mat png = cv::imread(dir_ + "/mosaic_region_0.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(png.empty()) << "region_0's mosaic was not saved in " << dir_;
  EXPECT_EQ(png.type(), CV_8UC1);
  EXPECT_EQ(png.cols, static_cast<int>(closed.width_px()));  // image_max_px 2048: /mosaic/image is the canvas
  EXPECT_EQ(png.rows, static_cast<int>(closed.height_px()));
  const YAML::Node yaml = YAML::LoadFile(dir_ + "/mosaic_region_0.yaml");
  EXPECT_EQ(yaml["frame_count"].as<int>(), 20);
  EXPECT_DOUBLE_EQ(yaml["um_per_pixel"].as<double>(), kUmPerPx);
  EXPECT_NEAR(yaml["origin_x_px"].as<double>(), closed.origin_x_px(), 1e-9);
  EXPECT_FALSE(yaml["origin_pose_known"].as<bool>());

  // COMMAND_START naming another region switches too; an unnamed new region is numbered.
  send_request(endoscan_msgs::msg::ScanRequest_Constants::COMMAND_START, "r3");
  send_request(endoscan_msgs::msg::ScanRequest_Constants::COMMAND_NEW_REGION, "");
  ASSERT_TRUE(wait_until([&] { return inbox_.info("region_3").has_value(); }, kWaitS));
  EXPECT_TRUE(inbox_.info("r3").has_value());
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/mosaic_r2.png"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/mosaic_r3.png")) << "an empty region is not saved";
  send_path(0, 5, 40);
  ASSERT_TRUE(wait_for_shifts(45));
  stop_mosaicker();
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/mosaic_region_3.png")) << "the current region is saved on stop";
}

// A request sent before discovery reached the mosaicker is lost; the executive's status is not.
// While the executive scans, a request it ignores must not close the mosaic being built.
TEST_F(MosaickerComponent, FollowsTheExecutivesRegionAndIgnoresRequestsWhileItScans) {
  start_mosaicker();
  send_status("GLOBAL", "missed");
  ASSERT_TRUE(wait_until([&] { return inbox_.info("missed").has_value(); }, kWaitS)) << "status did not start the region";
  send_status("LOCAL", "missed");
  send_path(0, 20, 0);
  ASSERT_TRUE(wait_for_shifts(20));
  expect_track(0, 20, 0, 0, "missed", 0);
  send_status("LOCAL", "missed");
  send_request(endoscan_msgs::msg::ScanRequest_Constants::COMMAND_START, "refused");
  send_path(20, 10, 20);
  ASSERT_TRUE(wait_for_shifts(30));
  expect_track(20, 10, 20, 0, "missed", 20);  // same region, numbering and origin
  EXPECT_FALSE(inbox_.info("refused").has_value());
  // A DONE status still names the old region; the next request starts a new one, and that
  // old status must not reopen the old region.
  send_status("DONE", "missed");
  // Status and request travel on different topics: repeat the request until the DONE is in.
  ASSERT_TRUE(wait_until([&] {
    send_request(endoscan_msgs::msg::ScanRequest_Constants::COMMAND_START, "next");
    return inbox_.info("next").has_value();
  }, kWaitS));
  send_status("DONE", "missed");
  send_path(40, 5, 30);
  ASSERT_TRUE(wait_for_shifts(35));
  expect_track(40, 5, 30, 40, "next", 0);
}

// Out of contact the probe moves on: the camera's track of the tip (through T_C^I) tells the
// mosaicker where the first frame after the gap lies, farther than its own search reaches.
TEST_F(MosaickerComponent, TheCameraCarriesThePositionAcrossAContactGap) {
  start_mosaicker();
  const Eigen::Vector3d origin_m(0.002, -0.001, 0.07);
  auto pose_at = [&](int k) {  // the camera's view of the tip at path point k (T_C^I = identity)
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const cv::Point2d d_um = (point(k) - point(0)) * kUmPerPx;
    T.translation() = origin_m + Eigen::Vector3d(d_um.x, d_um.y, 0.0) * 1e-6;
    return endoscan::geometry::to_pose_stamped(T, 0, "camera");
  };
  auto send_pose = [&](int k, int stamp_index) {
    geometry_msgs::msg::PoseStamped msg = pose_at(k);
    msg.header().stamp(endoscan::core::to_time_msg(stamp_of(stamp_index)));
    pose_pub_->publish(msg);
    std::this_thread::sleep_for(std::chrono::milliseconds(3));  // best effort, depth 5: no bursts
  };
  constexpr int kGapEnd = 90;
  ASSERT_GT(cv::norm(point(kGapEnd) - point(19)), 100.0) << "the gap must outrun the 60 px lost search";
  for (int k = 0; k < 20; ++k) send_pose(k, k);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  send_path(0, 20, 0);
  ASSERT_TRUE(wait_for_shifts(20));
  ASSERT_TRUE(wait_until([&] {
    const auto info = inbox_.info("region_0", 20);
    return info && info->origin_pose_known();
  }, kWaitS));
  const cv::Mat dark = cv::Mat::zeros(endoscan::test::kPcleFramePx, endoscan::test::kPcleFramePx, CV_8UC1);
  for (int k = 20; k < kGapEnd; ++k) {
    send_pose(k, k);
    send(to_msg(dark, stamp_of(k), "mono8"));
  }
  for (int k = kGapEnd; k < kGapEnd + 5; ++k) send_pose(k, k);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  send_path(kGapEnd, 5, kGapEnd);
  ASSERT_TRUE(wait_for_shifts(kGapEnd + 5));
  const std::optional<MosaicShift> after = inbox_.shift(stamp_of(kGapEnd));
  ASSERT_TRUE(after && after->valid()) << "the first frame after the gap was not placed";
  const cv::Point2d truth_um = (point(kGapEnd) - point(0)) * kUmPerPx;
  EXPECT_LT(std::hypot(after->x_um() - truth_um.x, after->y_um() - truth_um.y), 2.0 * kUmPerPx)
      << "at (" << after->x_um() << ", " << after->y_um() << ") um, truth (" << truth_um.x << ", " << truth_um.y << ")";
}

// The camera's track checks registration: once the camera sees the frames 200 um from where
// they register, beyond camera_gate_um of its track plus the offset the earlier frames
// showed, a frame is placed on that track and tracking goes on from there. Without the gate
// the mosaic would stay 200 um from the camera.
TEST_F(MosaickerComponent, AFrameFarFromTheCamerasTrackIsPlacedOnIt) {
  start_mosaicker({{"camera_gate_um", "100"}});
  const Eigen::Vector3d origin_m(0.002, -0.001, 0.07);
  constexpr double kCameraJumpUm = 200.0;
  constexpr int kJumpFrame = 30;
  constexpr int kFrames = 70;
  auto send_pose = [&](int k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const cv::Point2d d_um = (point(k) - point(0)) * kUmPerPx + cv::Point2d(k >= kJumpFrame ? kCameraJumpUm : 0.0, 0.0);
    T.translation() = origin_m + Eigen::Vector3d(d_um.x, d_um.y, 0.0) * 1e-6;
    pose_pub_->publish(endoscan::geometry::to_pose_stamped(T, stamp_of(k), "camera"));
    std::this_thread::sleep_for(std::chrono::milliseconds(3));  // best effort: no bursts
  };
  for (int first = 0; first < kFrames; first += 10) {  // each frame's poses before it
    for (int k = first; k < first + 10; ++k) send_pose(k);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    send_path(first, 10, first);
    ASSERT_TRUE(wait_for_shifts(first + 10));
  }
  std::optional<int> first_placed;
  for (int k = 0; k < kFrames; ++k) {
    const std::optional<MosaicShift> shift = inbox_.shift(stamp_of(k));
    ASSERT_TRUE(shift && shift->valid()) << "frame " << k;
    if (shift->ncc() == 0.0 && k > 0 && !first_placed) first_placed = k;
  }
  ASSERT_TRUE(first_placed) << "no frame was placed on the camera's track";
  EXPECT_GE(*first_placed, kJumpFrame);
  const MosaicShift last = *inbox_.shift(stamp_of(kFrames - 1));
  const MosaicShift placed = *inbox_.shift(stamp_of(*first_placed));
  const double truth_x_um = (point(kFrames - 1).x - point(0).x) * kUmPerPx;
  EXPECT_GT(last.x_um() - truth_x_um, kCameraJumpUm - 100.0) << "within the gate of the camera's track";
  const cv::Point2d moved_um = (point(kFrames - 1) - point(*first_placed)) * kUmPerPx;
  EXPECT_NEAR(last.y_um() - placed.y_um(), moved_um.y, 5.0) << "tracked on from the placed frame";
}

TEST_F(MosaickerComponent, BadParametersAreRefusedNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"lost_min_ncc", "1.5"},   {"camera_offset_frames", "0"}, {"camera_gate_um", "1"},
      {"max_frame_gap_ms", "0"}, {"edge_coherence", "-1"},      {"lost_search_px", "1000"},
  };
  for (const auto& [key, value] : bad) {
    endoscan::core::Params params("mosaicker", {});
    params.set(key, value, "test");
    endoscan::core::Node node(*context_, "mosaicker", params);
    try {
      endoscan::pcle::MosaickerComponent component(node, node.params());
      ADD_FAILURE() << key << ": " << value << " was accepted";
    } catch (const endoscan::core::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST_F(MosaickerComponent, OriginPoseIsTheCameraPoseAtTheRegionsFirstFrame) {
  start_mosaicker({{"image_rotation_deg", "90"}});
  Eigen::Isometry3d T_camera_tip = Eigen::Isometry3d::Identity();
  T_camera_tip.translate(Eigen::Vector3d(0.01, -0.02, 0.12));
  T_camera_tip.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1.0, 2.0, 3.0).normalized()));
  // Too old for the first frame (1 s before it), then one 20 ms before it.
  pose_pub_->publish(endoscan::geometry::to_pose_stamped(Eigen::Isometry3d::Identity(), stamp_of(-80), "camera"));
  pose_pub_->publish(endoscan::geometry::to_pose_stamped(T_camera_tip, stamp_of(-2), "camera"));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  send_path(0, 10, 0);
  ASSERT_TRUE(wait_until([&] {
    const auto info = inbox_.info("region_0", 10);
    return info && info->origin_pose_known();
  }, kWaitS));
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  ASSERT_TRUE(endoscan::geometry::from_pose_msg(inbox_.info("region_0", 10)->origin_pose(), &origin));
  // T_C^I = T_C^D * T_D^I, T_D^I a quarter turn about the probe axis z_D.
  const Eigen::Isometry3d expected = T_camera_tip * Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitZ());
  EXPECT_LT((origin.translation() - expected.translation()).norm(), 1e-9);
  EXPECT_LT((origin.linear() - expected.linear()).norm(), 1e-6);

  // A new region whose first frame has no pose near it: unknown, even with old poses around.
  send_request(endoscan_msgs::msg::ScanRequest_Constants::COMMAND_NEW_REGION, "r2");
  ASSERT_TRUE(wait_until([&] { return inbox_.info("r2").has_value(); }, kWaitS));
  send_path(0, 10, 200);
  ASSERT_TRUE(wait_until([&] { return inbox_.info("r2", 10).has_value(); }, kWaitS));
  EXPECT_FALSE(inbox_.info("r2", 10)->origin_pose_known());
  // A pose of the first frame's time arriving late (marker latency) still sets it.
  pose_pub_->publish(endoscan::geometry::to_pose_stamped(T_camera_tip, stamp_of(201), "camera"));
  ASSERT_TRUE(wait_until([&] {
    const auto info = inbox_.info("r2", 10);
    return info && info->origin_pose_known();
  }, kWaitS));
}

}  // namespace
