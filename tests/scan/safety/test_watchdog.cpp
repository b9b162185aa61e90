// The watchdog: stale /probe/pose, tracking lost (or silent) beyond its timeout, stale
// measured_cp, a stale command, and stamps from the future each hold; fresh inputs resume
// without a reset. Timeouts are exact: age == timeout passes, one nanosecond more holds.
#include "safety_rig.hpp"

#include <gtest/gtest.h>

#include <string>

namespace {

using namespace safety_test;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(Watchdog, StalePoseHoldsThenRecovers) {
  Rig rig;  // pose timeout 100 ms
  const Eigen::Isometry3d target = rig.measured;
  const std::int64_t pose_stamp = rig.now_ns;
  rig.advance_ms(100.0);
  rig.safety.feed_tracking(true, rig.now_ns);
  ASSERT_TRUE(rig.safety.feed_measured_cp(rig.measured, rig.now_ns).is_ok());
  EXPECT_EQ(rig.send(target).action, SafetyAction::kPass);  // exactly 100 ms old: fresh
  rig.now_ns += 1;
  const SafetyDecision d = rig.send(target);
  EXPECT_EQ(d.action, SafetyAction::kHold);
  EXPECT_EQ(d.reason, SafetyReason::kStalePose);
  EXPECT_FALSE(d.sends());
  EXPECT_TRUE(contains(d.message, "/probe/pose is stale: 100.0 ms old")) << d.message;
  rig.safety.feed_pose(pose_stamp - 5 * kMsNs);  // an older stamp does not make it fresh
  EXPECT_EQ(rig.send(target).action, SafetyAction::kHold);
  rig.safety.feed_pose(rig.now_ns);
  EXPECT_EQ(rig.send(target).action, SafetyAction::kPass);  // no reset needed
  EXPECT_EQ(rig.safety.status().count(SafetyReason::kStalePose), 2u);
}

TEST(Watchdog, TrackingLostBeyondTimeoutHolds) {
  Rig rig;  // tracking timeout 200 ms
  const Eigen::Isometry3d target = rig.measured;
  // Lost for 160 ms: still sent (the filter predicts through short dropouts).
  for (int i = 1; i <= 4; ++i) {
    rig.advance_ms(40.0);
    rig.safety.feed_pose(rig.now_ns);
    rig.safety.feed_tracking(false, rig.now_ns);
    ASSERT_TRUE(rig.safety.feed_measured_cp(rig.measured, rig.now_ns).is_ok());
    EXPECT_EQ(rig.send(target).action, SafetyAction::kPass) << i;
  }
  rig.advance_ms(41.0);
  rig.safety.feed_pose(rig.now_ns);
  rig.safety.feed_tracking(false, rig.now_ns);
  ASSERT_TRUE(rig.safety.feed_measured_cp(rig.measured, rig.now_ns).is_ok());
  const SafetyDecision d = rig.send(target);
  EXPECT_EQ(d.action, SafetyAction::kHold);
  EXPECT_EQ(d.reason, SafetyReason::kTrackingLost);
  EXPECT_TRUE(contains(d.message, "tracking lost for 201.0 ms")) << d.message;
  rig.safety.feed_tracking(true, rig.now_ns);
  EXPECT_EQ(rig.send(target).action, SafetyAction::kPass);
}

TEST(Watchdog, NoTrackingReportHolds) {
  Rig rig;
  rig.advance_ms(250.0);
  rig.safety.feed_pose(rig.now_ns);
  ASSERT_TRUE(rig.safety.feed_measured_cp(rig.measured, rig.now_ns).is_ok());
  const SafetyDecision d = rig.send(rig.measured);
  EXPECT_EQ(d.reason, SafetyReason::kTrackingLost);
  EXPECT_TRUE(contains(d.message, "no tracking report for 250.0 ms")) << d.message;
}

TEST(Watchdog, StaleMeasuredCpHoldsThenRecovers) {
  Rig rig;  // measured_cp timeout 50 ms
  rig.advance_ms(60.0);
  rig.safety.feed_pose(rig.now_ns);
  rig.safety.feed_tracking(true, rig.now_ns);
  const SafetyDecision d = rig.send(rig.measured);
  EXPECT_EQ(d.action, SafetyAction::kHold);
  EXPECT_EQ(d.reason, SafetyReason::kStaleMeasuredCp);
  EXPECT_TRUE(contains(d.message, "measured_cp is stale: 60.0 ms old")) << d.message;
  ASSERT_TRUE(rig.safety.feed_measured_cp(rig.measured, rig.now_ns).is_ok());
  EXPECT_EQ(rig.send(rig.measured).action, SafetyAction::kPass);
}

TEST(Watchdog, NothingReceivedHolds) {
  SafetySupervisor safety;
  safety.feed_robot_state("ENABLED", true, false);
  const SafetyDecision d = safety.check({0, Eigen::Isometry3d::Identity()}, 0);
  EXPECT_EQ(d.action, SafetyAction::kHold);
  EXPECT_EQ(d.reason, SafetyReason::kStaleMeasuredCp);
  EXPECT_TRUE(contains(d.message, "never received")) << d.message;
}

TEST(Watchdog, StaleCommandHolds) {
  Rig rig;  // command timeout 100 ms
  const SafetyDecision d = rig.safety.check({rig.now_ns - 101 * kMsNs, rig.measured}, rig.now_ns);
  EXPECT_EQ(d.action, SafetyAction::kHold);
  EXPECT_EQ(d.reason, SafetyReason::kStaleCommand);
  EXPECT_EQ(rig.safety.check({rig.now_ns - 99 * kMsNs, rig.measured}, rig.now_ns).action,
            SafetyAction::kPass);
}

TEST(Watchdog, StampFromTheFutureHolds) {
  Rig rig;
  rig.safety.feed_pose(rig.now_ns + 1000 * kMsNs);  // a clock jump on the sender
  const SafetyDecision d = rig.send(rig.measured);
  EXPECT_EQ(d.reason, SafetyReason::kStalePose);
  EXPECT_TRUE(contains(d.message, "in the future")) << d.message;
}

TEST(Watchdog, KinematicsOnlyIgnoresPoseAndTracking) {
  SafetyOptions options;
  options.watch_pose = false;
  options.watch_tracking = false;
  SafetySupervisor safety;
  ASSERT_TRUE(safety.configure(options).is_ok());
  safety.feed_robot_state("ENABLED", true, false);
  const Eigen::Isometry3d T = pose_mm(10.0, 0.0, -50.0);
  ASSERT_TRUE(safety.feed_measured_cp(T, 5 * kMsNs).is_ok());
  EXPECT_EQ(safety.check({5 * kMsNs, T}, 5 * kMsNs).action, SafetyAction::kPass);
}

TEST(Watchdog, NanMeasuredCpRejectedAndCounted) {
  Rig rig;
  Eigen::Isometry3d bad = rig.measured;
  bad.translation().y() = std::nan("");
  const auto s = rig.safety.feed_measured_cp(bad, rig.now_ns + 1);
  ASSERT_FALSE(s.is_ok());
  EXPECT_TRUE(contains(s.message(), "measured_cp is not finite")) << s.message();
  EXPECT_EQ(rig.safety.status().rejected_inputs, 1u);
  const SafetyDecision d = rig.send(rig.measured);  // the last good one is still the reference
  EXPECT_EQ(d.action, SafetyAction::kPass);
  rig.advance_ms(60.0);  // and it goes stale like any other
  rig.safety.feed_pose(rig.now_ns);
  rig.safety.feed_tracking(true, rig.now_ns);
  EXPECT_FALSE(rig.safety.feed_measured_cp(bad, rig.now_ns).is_ok());
  EXPECT_EQ(rig.send(rig.measured).reason, SafetyReason::kStaleMeasuredCp);
}

}  // namespace
