// Timestamp order: late measurements replayed to the in-order result, too-late ones rejected
// and counted; predict-only queries; the Euler angle wrap.
#include "probe_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace endoscan::scan::test {
namespace {

KalmanPoseFilter feed(std::vector<Delivery> all, FusionMode fusion, bool stamp_order,
                      const ProbeSim& sim) {
  if (stamp_order) {
    std::stable_sort(all.begin(), all.end(), [](const Delivery& a, const Delivery& b) {
      const std::int64_t sa = a.camera ? a.cam.stamp_ns : a.pcle.stamp_ns;
      const std::int64_t sb = b.camera ? b.cam.stamp_ns : b.pcle.stamp_ns;
      return sa < sb;
    });
  }
  KalmanPoseFilter f;
  PoseFilterOptions o;
  o.fusion = fusion;
  EXPECT_TRUE(f.configure(o));
  EXPECT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  for (const Delivery& d : all) EXPECT_TRUE(deliver(f, d));
  return f;
}

class LateMeasurements : public ::testing::TestWithParam<FusionMode> {};

TEST_P(LateMeasurements, ArrivalOrderGivesTheStampOrderEstimate) {
  SimConfig c;
  c.duration_s = 6.0;
  ProbeSim sim(c);
  const std::vector<Delivery> all = sim.deliveries(true, 0.04);
  const KalmanPoseFilter late = feed(all, GetParam(), false, sim);
  const KalmanPoseFilter ordered = feed(all, GetParam(), true, sim);
  EXPECT_GT(late.counters().late_replayed, 100U);
  EXPECT_EQ(ordered.counters().late_replayed, 0U);
  EXPECT_EQ(late.counters().rejected_too_old, 0U);
  for (const double t : ticks(5.6, 6.2, 0.0137)) {  // inside the history and predicted beyond
    PoseEstimate a;
    PoseEstimate b;
    ASSERT_TRUE(late.estimate_at(ns(t), &a));
    ASSERT_TRUE(ordered.estimate_at(ns(t), &b));
    EXPECT_LT((a.pose.matrix() - b.pose.matrix()).cwiseAbs().maxCoeff(), 1e-9) << t;
    EXPECT_LT((a.velocity_mps - b.velocity_mps).cwiseAbs().maxCoeff(), 1e-9) << t;
    EXPECT_LT((a.covariance - b.covariance).cwiseAbs().maxCoeff(), 1e-9) << t;
  }
}

INSTANTIATE_TEST_SUITE_P(BothModes, LateMeasurements,
                         ::testing::Values(FusionMode::kSequential, FusionMode::kAveraged));

TEST(PoseFilterOrdering, TooLateMeasurementsAreRejectedAndCounted) {
  ProbeSim sim;
  KalmanPoseFilter f;
  ASSERT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  for (const double t : ticks(0.0, 2.0, 0.04)) ASSERT_TRUE(f.add_camera(sim.camera_at(t)));
  PoseEstimate before;
  ASSERT_TRUE(f.estimate_at(ns(2.0), &before));
  const core::Status cam = f.add_camera(sim.camera_at(1.3));  // 0.66 s late, window 0.5 s
  EXPECT_FALSE(cam);
  EXPECT_NE(cam.message().find("window_s"), std::string::npos) << cam.message();
  EXPECT_FALSE(f.add_pcle(sim.pcle_at(1.0)));
  EXPECT_EQ(f.counters().rejected_too_old, 2U);
  EXPECT_TRUE(f.add_camera(sim.camera_at(1.7)));  // 0.26 s late: replayed
  EXPECT_EQ(f.counters().late_replayed, 1U);
  PoseEstimate after;
  ASSERT_TRUE(f.estimate_at(ns(2.0), &after));
  EXPECT_GT((after.pose.translation() - before.pose.translation()).norm(), 0.0);
}

TEST(PoseFilterOrdering, EstimatesBetweenMeasurementsAndStaleOnesRefused) {
  ProbeSim sim;
  KalmanPoseFilter f;
  PoseEstimate e;
  EXPECT_FALSE(f.estimate_at(0, &e));  // nothing yet
  ASSERT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  ASSERT_TRUE(f.add_pcle(sim.pcle_at(0.0)));
  EXPECT_FALSE(f.estimate_at(ns(0.001), &e));  // pCLE alone cannot initialise
  EXPECT_FALSE(f.initialized());
  for (const double t : ticks(0.003, 3.0, 0.04)) ASSERT_TRUE(f.add_camera(sim.camera_at(t)));
  EXPECT_TRUE(f.initialized());
  const std::int64_t newest = f.newest_stamp_ns();
  // Predict-only: queries at 80 Hz+ between measurements leave the filter untouched.
  for (std::int64_t s = newest; s < newest + 40 * kMs; s += 5 * kMs) {
    ASSERT_TRUE(f.estimate_at(s, &e));
    EXPECT_LT((e.pose.translation() - sim.position(static_cast<double>(s) * 1e-9)).norm(), 2e-4);
  }
  EXPECT_EQ(f.newest_stamp_ns(), newest);
  EXPECT_TRUE(f.estimate_at(newest + 400 * kMs, &e));
  EXPECT_FALSE(f.estimate_at(newest + 600 * kMs, &e));  // beyond max_prediction_s: stale
  EXPECT_FALSE(f.estimate_at(newest - 2000 * kMs, &e));  // older than the history
}

TEST(PoseFilterOrdering, YawCrossingPlusMinus180DoesNotJump) {
  SimConfig c;
  c.duration_s = 4.0;
  c.yaw0_rad = 160.0 * kDeg;  // about the plane normal; the camera-frame yaw crosses 180 too
  c.yaw_rate_radps = 15.0 * kDeg;
  ProbeSim sim(c);
  KalmanPoseFilter f;
  ASSERT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  const std::vector<Delivery> all = sim.deliveries(true, 0.0);
  std::size_t next = 0;
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  double max_step = 0.0;
  double max_error = 0.0;
  double min_yaw = 10.0;
  double max_yaw = -10.0;
  for (const double t : ticks(0.006, c.duration_s, 0.0125)) {
    for (; next < all.size() && all[next].arrival_ns <= ns(t); ++next) {
      ASSERT_TRUE(deliver(f, all[next]));
    }
    PoseEstimate e;
    if (!f.estimate_at(ns(t), &e)) continue;
    const Eigen::Quaterniond q(e.pose.linear());
    if (t > 0.5) {
      max_step = std::max(max_step, angle_between(q, previous));
      max_error = std::max(max_error, angle_between(q, sim.orientation(t)));
      min_yaw = std::min(min_yaw, e.rpy_rad.z());
      max_yaw = std::max(max_yaw, e.rpy_rad.z());
    }
    previous = q;
  }
  EXPECT_GT(max_yaw, 170.0 * kDeg);  // the state's yaw did wrap...
  EXPECT_LT(min_yaw, -170.0 * kDeg);
  EXPECT_LT(max_step, 0.5 * kDeg);  // ...the pose did not (15 deg/s: 0.19 deg per 12.5 ms)
  EXPECT_LT(max_error, 1.0 * kDeg);
}

TEST(PoseFilterOrdering, EulerConversionPicksTheTripleNearestThePrediction) {
  const Eigen::Vector3d rpy(0.3, 89.9 * kDeg, -0.2);
  const Eigen::Quaterniond q = quaternion_from_rpy(rpy);
  const Eigen::Vector3d back = rpy_from_quaternion(q, rpy);
  EXPECT_LT(quaternion_from_rpy(back).angularDistance(q), 1e-9);
  const Eigen::Vector3d other =
      rpy_from_quaternion(q, Eigen::Vector3d(0.3 + kPi, kPi - rpy.y(), -0.2 + kPi));
  EXPECT_LT(quaternion_from_rpy(other).angularDistance(q), 1e-9);
  EXPECT_GT(std::abs(other.y()), 90.0 * kDeg);
  EXPECT_NEAR(wrap_angle(3.0 * kPi + 0.1), -kPi + 0.1, 1e-12);
}

}  // namespace
}  // namespace endoscan::scan::test
