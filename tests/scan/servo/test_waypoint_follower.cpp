// The waypoint follower: positions along a polyline at the given speed, lerp + slerp between
// the bracketing waypoints, the angular limit for turns on the spot, progress counts and the
// end of the path.
#include "servo_scene.hpp"

#include "endoscan/scan/waypoint_follower.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

using endoscan::scan::FollowerSample;
using endoscan::scan::WaypointFollower;
using endoscan::scan::WaypointFollowerOptions;
using servo_test::make_pose;

FollowerSample sample_at(const WaypointFollower& follower, double t_s) {
  FollowerSample s;
  const auto status = follower.sample(t_s, &s);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return s;
}

/// Three waypoints 1 mm apart along x, then 2 mm along y, at one orientation.
std::vector<Eigen::Isometry3d> l_path() {
  const Eigen::Isometry3d base = make_pose(0.3, {0.0, 1.0, 0.0}, {0.01, 0.0, 0.15});
  std::vector<Eigen::Isometry3d> path(3, base);
  path[1].translation() += Eigen::Vector3d(0.001, 0.0, 0.0);
  path[2].translation() += Eigen::Vector3d(0.001, 0.002, 0.0);
  return path;
}

TEST(WaypointFollower, MovesAlongThePathAtTheGivenSpeed) {
  WaypointFollower follower;
  WaypointFollowerOptions options;
  options.speed_mm_s = 2.0;
  const std::vector<Eigen::Isometry3d> path = l_path();
  ASSERT_TRUE(follower.set_path(path, options).is_ok());
  EXPECT_NEAR(follower.duration_s(), 1.5, 1e-12);  // 3 mm at 2 mm/s
  EXPECT_NEAR(follower.arrival_s(1), 0.5, 1e-12);
  const Eigen::Vector3d p0 = path[0].translation();
  EXPECT_TRUE(sample_at(follower, 0.25).pose.translation().isApprox(
      p0 + Eigen::Vector3d(0.0005, 0.0, 0.0), 1e-12));
  EXPECT_TRUE(sample_at(follower, 1.0).pose.translation().isApprox(
      p0 + Eigen::Vector3d(0.001, 0.001, 0.0), 1e-12));
  // The speed between samples 10 ms apart is 2 mm/s everywhere except across the corner.
  for (int k = 0; k < 149; ++k) {
    const double t = 0.01 * k;
    if (k == 49) continue;  // 0.49-0.50 s: across the corner
    const double d_mm = 1e3 * (sample_at(follower, t + 0.01).pose.translation() -
                               sample_at(follower, t).pose.translation())
                                  .norm();
    EXPECT_NEAR(d_mm / 0.01, 2.0, 1e-6) << "t = " << t;
  }
}

TEST(WaypointFollower, InterpolatesTranslationAndRotationTogether) {
  const Eigen::Isometry3d a = make_pose(0.2, {1.0, 0.0, 0.0}, {0.0, 0.0, 0.1});
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
  Eigen::Isometry3d b = a;
  b.linear() = a.linear() * Eigen::AngleAxisd(4.0 * servo_test::kDegToRad, axis);
  b.translation() += Eigen::Vector3d(0.0, 0.0, 0.002);
  WaypointFollower follower;
  ASSERT_TRUE(follower.set_path({a, b}, WaypointFollowerOptions{}).is_ok());
  ASSERT_NEAR(follower.duration_s(), 2.0, 1e-12);  // 2 mm at 1 mm/s; 4 deg at 10 deg/s is 0.4 s
  for (const double s : {0.1, 0.5, 0.8}) {
    const FollowerSample sample = sample_at(follower, 2.0 * s);
    EXPECT_TRUE(sample.pose.translation().isApprox(
        (1.0 - s) * a.translation() + s * b.translation(), 1e-12));
    // The rotation from a is s of the 4 degrees, about the same axis (a slerp).
    const Eigen::AngleAxisd relative(a.linear().transpose() * sample.pose.linear());
    EXPECT_NEAR(relative.angle(), s * 4.0 * servo_test::kDegToRad, 1e-9) << "s = " << s;
    EXPECT_TRUE(relative.axis().isApprox(axis, 1e-6));
  }
}

TEST(WaypointFollower, TurnsOnTheSpotAtTheAngularSpeed) {
  const Eigen::Isometry3d a = make_pose(0.2, {1.0, 0.0, 0.0}, {0.0, 0.0, 0.1});
  Eigen::Isometry3d b = a;
  b.linear() = a.linear() * Eigen::AngleAxisd(20.0 * servo_test::kDegToRad, Eigen::Vector3d::UnitZ());
  WaypointFollower follower;
  WaypointFollowerOptions options;
  options.angular_speed_deg_s = 5.0;
  ASSERT_TRUE(follower.set_path({a, b, b}, options).is_ok());  // and a duplicate: no time
  EXPECT_NEAR(follower.duration_s(), 4.0, 1e-9);
  const FollowerSample mid = sample_at(follower, 1.0);
  EXPECT_NEAR(Eigen::AngleAxisd(a.linear().transpose() * mid.pose.linear()).angle(),
              5.0 * servo_test::kDegToRad, 1e-9);
  EXPECT_TRUE(mid.pose.translation().isApprox(a.translation(), 1e-15));
}

TEST(WaypointFollower, CountsProgressAndReachesTheEnd) {
  WaypointFollower follower;
  const std::vector<Eigen::Isometry3d> path = servo_test::desired_path(10);
  ASSERT_TRUE(follower.set_path(path, WaypointFollowerOptions{}).is_ok());
  EXPECT_EQ(follower.waypoint_count(), 10);
  int last_index = 0;
  double last_fraction = -1.0;
  const int steps = static_cast<int>(std::ceil(follower.duration_s() / 0.05));
  for (int k = 0; k < steps; ++k) {
    const double t = 0.05 * k;
    const FollowerSample s = sample_at(follower, t);
    EXPECT_EQ(s.waypoint_count, 10);
    EXPECT_FALSE(s.finished);
    EXPECT_GE(s.waypoint_index, last_index);
    EXPECT_EQ(s.waypoint_index, s.segment + 1);
    EXPECT_GE(t, follower.arrival_s(s.segment));
    EXPECT_LT(t, follower.arrival_s(s.waypoint_index));
    EXPECT_GT(s.progress_fraction, last_fraction);
    last_index = s.waypoint_index;
    last_fraction = s.progress_fraction;
  }
  EXPECT_EQ(last_index, 9);
  // At every waypoint's arrival time the desired pose is that waypoint, exactly.
  for (int i = 0; i < 9; ++i) {
    const FollowerSample s = sample_at(follower, follower.arrival_s(i));
    EXPECT_TRUE(s.pose.isApprox(path[static_cast<std::size_t>(i)], 1e-15)) << "waypoint " << i;
    EXPECT_EQ(s.waypoint_index, i + 1);
  }
  for (const double t : {follower.duration_s(), follower.duration_s() + 100.0}) {
    const FollowerSample end = sample_at(follower, t);
    EXPECT_TRUE(end.finished);
    EXPECT_EQ(end.waypoint_index, 9);
    EXPECT_DOUBLE_EQ(end.progress_fraction, 1.0);
    EXPECT_TRUE(end.pose.isApprox(path.back(), 1e-15));
  }
}

TEST(WaypointFollower, ASingleWaypointIsReachedAtOnce) {
  WaypointFollower follower;
  const Eigen::Isometry3d only = servo_test::desired_path(1).front();
  ASSERT_TRUE(follower.set_path({only}, WaypointFollowerOptions{}).is_ok());
  const FollowerSample s = sample_at(follower, 0.0);
  EXPECT_TRUE(s.finished);
  EXPECT_EQ(s.waypoint_index, 0);
  EXPECT_EQ(s.waypoint_count, 1);
  EXPECT_TRUE(s.pose.isApprox(only, 1e-15));
}

}  // namespace
