// GapBridge: the camera's track of the tip in mosaic pixels, unlagged by the marker's latency,
// and the offset the registered frames teach it, which one false match cannot drag along.
#include <endoscan/pcle/gap_bridge.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace endoscan::pcle {
namespace {

constexpr double kUmPerPx = 0.8;
constexpr std::int64_t kMarkerPeriodNs = 40'000'000;  // 25 Hz
constexpr double kSpeedMPerS = 1e-3;                   // the scan's 1 mm/s

/// The true tip at t_ns: along the image's x axis at 1 mm/s from the origin (0, 0, 0.1 m).
Eigen::Vector3d tip_at(std::int64_t t_ns) {
  return {kSpeedMPerS * static_cast<double>(t_ns) * 1e-9, 0.0, 0.1};
}

Eigen::Isometry3d pose_at(std::int64_t t_ns, const Eigen::Vector3d& noise_m = Eigen::Vector3d::Zero()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = tip_at(t_ns) + noise_m;
  return T;
}

Eigen::Isometry3d origin() { return pose_at(0); }

/// Poses every 40 ms from 0 up to and including newest_ns.
void add_track(GapBridge* bridge, std::int64_t newest_ns) {
  for (std::int64_t t = 0; t <= newest_ns; t += kMarkerPeriodNs) bridge->add_pose(t, pose_at(t));
}

TEST(GapBridge, TheTipAtAFramesStampIsNotLaggedByTheMarkersLatency) {
  GapBridge bridge;
  add_track(&bridge, 1'000'000'000);
  bridge.start_region(origin(), kUmPerPx);
  // The frame is 70 ms newer than the newest pose: a mean of the recent poses would put it
  // 70 um or more behind.
  const std::int64_t frame_ns = 1'070'000'000;
  const std::optional<cv::Point2d> px = bridge.camera_px(frame_ns);
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x * kUmPerPx, 1070.0, 1.0);
  EXPECT_NEAR(px->y * kUmPerPx, 0.0, 1.0);
}

TEST(GapBridge, TheTrackIsInTheImageAxesOfTheRegionsOrigin) {
  GapBridge bridge;
  add_track(&bridge, 1'000'000'000);
  Eigen::Isometry3d turned = origin();
  turned.linear() = Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  bridge.start_region(turned, kUmPerPx);
  // The camera's +x is the image's -y when the image is turned by +90 deg about z.
  const std::optional<cv::Point2d> px = bridge.camera_px(1'000'000'000);
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x * kUmPerPx, 0.0, 1.0);
  EXPECT_NEAR(px->y * kUmPerPx, -1000.0, 1.0);
}

TEST(GapBridge, NothingWithoutAnOriginOrWithoutPosesAroundTheStamp) {
  GapBridge bridge;
  add_track(&bridge, 1'000'000'000);
  EXPECT_FALSE(bridge.camera_px(500'000'000)) << "no origin yet";
  bridge.start_region(origin(), kUmPerPx);
  EXPECT_TRUE(bridge.camera_px(500'000'000));
  EXPECT_TRUE(bridge.camera_px(1'100'000'000)) << "the marker's usual lag is bridged";
  EXPECT_FALSE(bridge.camera_px(1'400'000'000)) << "the newest pose is 0.4 s old";
  EXPECT_EQ(bridge.pose_lag_ns(1'100'000'000), 100'000'000);
  EXPECT_EQ(bridge.pose_lag_ns(990'000'000), -10'000'000) << "a pose after the stamp has arrived";
  bridge.clear_region();
  EXPECT_FALSE(bridge.predict(500'000'000));
  EXPECT_FALSE(bridge.has_origin());
}

// A raster's row end: the probe turns back at 1 s, and the poses stop there (the marker fell
// behind). A line through them, carried 0.4 s on, would put the frame 0.8 mm from the probe
// (it did, in the grid scans, and the frames placed there spoilt the mosaic).
TEST(GapBridge, NoEstimateFarPastTheNewestPoseWhereThePathMayHaveTurned) {
  GapBridge bridge;
  add_track(&bridge, 1'000'000'000);
  bridge.start_region(origin(), kUmPerPx);
  const std::int64_t frame_ns = 1'400'000'000;  // truth: back at x = 0.6 mm
  EXPECT_FALSE(bridge.predict(frame_ns));
  GapBridgeOptions patient;
  patient.max_extrapolation_ns = 500'000'000;
  GapBridge old_rule(patient);
  add_track(&old_rule, 1'000'000'000);
  old_rule.start_region(origin(), kUmPerPx);
  const std::optional<cv::Point2d> px = old_rule.predict(frame_ns);
  ASSERT_TRUE(px);
  EXPECT_GT(std::abs(px->x * kUmPerPx - 600.0), 700.0) << "the extrapolation this limit refuses";
}

TEST(GapBridge, PredictionsCarryTheOffsetTheRegisteredFramesShowed) {
  GapBridge bridge;
  add_track(&bridge, 2'000'000'000);
  bridge.start_region(origin(), kUmPerPx);
  // The mosaic lies 30 px right of and 20 px above the camera's track (its own drift plus the
  // camera's error), with 2 px of registration noise.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise_px(0.0, 2.0);
  const cv::Point2d offset_px(30.0, -20.0);
  for (std::int64_t t = 0; t <= 1'000'000'000; t += 12'500'000) {
    bridge.observe(t, *bridge.camera_px(t) + offset_px + cv::Point2d(noise_px(rng), noise_px(rng)));
  }
  // Across a gap of 0.6 s the frame is predicted where the offset says.
  const std::int64_t after_gap_ns = 1'600'000'000;
  const cv::Point2d predicted = *bridge.predict(after_gap_ns);
  const cv::Point2d expected = *bridge.camera_px(after_gap_ns) + offset_px;
  EXPECT_NEAR(predicted.x, expected.x, 1.0);
  EXPECT_NEAR(predicted.y, expected.y, 1.0);
}

TEST(GapBridge, OneFalseMatchMovesTheOffsetByItsShareOnly) {
  GapBridgeOptions options;
  options.offset_frames = 100;
  GapBridge bridge(options);
  add_track(&bridge, 2'000'000'000);
  bridge.start_region(origin(), kUmPerPx);
  std::int64_t t = 0;
  for (; t <= 1'500'000'000; t += 12'500'000) bridge.observe(t, *bridge.camera_px(t));
  // A false match 600 px (480 um) off, as on a grid's periodic lines.
  bridge.observe(t, *bridge.camera_px(t) + cv::Point2d(600.0, 0.0));
  const cv::Point2d predicted = *bridge.predict(t);
  EXPECT_NEAR(predicted.x - bridge.camera_px(t)->x, 6.0, 0.5) << "1/100 of the false offset";
}

TEST(GapBridge, TheOriginPoseIsTheNewestNearTheStamp) {
  GapBridge bridge;
  add_track(&bridge, 1'000'000'000);
  const std::optional<Eigen::Isometry3d> near = bridge.pose_near(505'000'000, 30'000'000);
  ASSERT_TRUE(near);
  EXPECT_NEAR(near->translation().x(), tip_at(520'000'000).x(), 1e-9) << "520 ms is newer than 480 ms";
  EXPECT_FALSE(bridge.pose_near(3'000'000'000, 100'000'000));
}

}  // namespace
}  // namespace endoscan::pcle
