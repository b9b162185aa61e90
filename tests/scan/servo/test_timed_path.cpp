// TimedPath: the pose at a time between stamped waypoints, hold before and after, bad paths.
#include "endoscan/scan/timed_path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using endoscan::scan::TimedPath;
constexpr std::int64_t kS = 1'000'000'000;

Eigen::Isometry3d pose_at(double x_mm, double yaw_deg) {
  Eigen::Isometry3d pose(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  pose.translation() = Eigen::Vector3d(x_mm * 1e-3, 0.0, 0.05);
  return pose;
}

TEST(TimedPath, InterpolatesBetweenTheBracketingStampsAndHoldsOutside) {
  TimedPath path;
  ASSERT_TRUE(path.set({10 * kS, 11 * kS, 13 * kS}, {pose_at(0, 0), pose_at(1, 10), pose_at(3, 10)}));
  const auto before = path.sample(9 * kS);
  EXPECT_NEAR(before.pose.translation().x(), 0.0, 1e-12);
  EXPECT_EQ(before.waypoint_index, 0);
  EXPECT_FALSE(before.finished);
  const auto mid = path.sample(10 * kS + kS / 2);
  EXPECT_NEAR(mid.pose.translation().x(), 0.5e-3, 1e-9);
  EXPECT_NEAR(Eigen::AngleAxisd(mid.pose.rotation()).angle() * 180.0 / M_PI, 5.0, 1e-6);
  EXPECT_EQ(mid.waypoint_index, 1);
  EXPECT_NEAR(mid.progress_fraction, 0.5 / 3.0, 1e-9);
  const auto late = path.sample(12 * kS);
  EXPECT_NEAR(late.pose.translation().x(), 2e-3, 1e-9);
  EXPECT_EQ(late.waypoint_index, 2);
  const auto after = path.sample(20 * kS);
  EXPECT_TRUE(after.finished);
  EXPECT_NEAR(after.pose.translation().x(), 3e-3, 1e-12);
  EXPECT_DOUBLE_EQ(after.progress_fraction, 1.0);
}

TEST(TimedPath, StampsFromArrivalsAndASinglePoseIsAHold) {
  EXPECT_EQ(TimedPath::stamps_from_arrivals(5 * kS, {0.0, 0.25, 1.5}),
            (std::vector<std::int64_t>{5 * kS, 5 * kS + kS / 4, 6 * kS + kS / 2}));
  TimedPath hold;
  ASSERT_TRUE(hold.set({kS}, {pose_at(2, 0)}));
  EXPECT_TRUE(hold.sample(0).pose.isApprox(pose_at(2, 0)));
  EXPECT_TRUE(hold.sample(2 * kS).finished);
}

TEST(TimedPath, RejectsBadPathsAndKeepsTheOldOne) {
  TimedPath path;
  ASSERT_TRUE(path.set({0, kS}, {pose_at(0, 0), pose_at(1, 0)}));
  EXPECT_FALSE(path.set({}, {}));
  EXPECT_FALSE(path.set({0}, {pose_at(0, 0), pose_at(1, 0)}));
  const auto backwards = path.set({kS, 0}, {pose_at(0, 0), pose_at(1, 0)});
  EXPECT_FALSE(backwards);
  EXPECT_NE(backwards.message().find("must not decrease"), std::string::npos);
  Eigen::Isometry3d bad = pose_at(0, 0);
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(path.set({0, kS}, {pose_at(0, 0), bad}));
  EXPECT_EQ(path.size(), 2);
  EXPECT_NEAR(path.sample(kS).pose.translation().x(), 1e-3, 1e-12);
}

}  // namespace
