// /safety/stop mid-stream (latched until reset, reset refused while a source holds it), the
// PSM's CRTK states (not enabled, paused, not homed, busy: hold; FAULT: latched stop, reset
// refused while in FAULT), NaN and non-rigid commands (stop), and the counters.
#include "safety_rig.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace {

using namespace safety_test;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// Ten small steps along x from the measured pose; each step 0.1 mm.
Eigen::Isometry3d step(const Rig& rig, int i) {
  Eigen::Isometry3d T = rig.measured;
  T.translation().x() += 0.1 * kMm * i;
  return T;
}

TEST(Stops, SafetyStopMidStreamLatchesUntilReset) {
  Rig rig;
  for (int i = 1; i <= 5; ++i) {
    rig.advance_ms(10.0);
    rig.fresh();
    ASSERT_EQ(rig.send(step(rig, i)).action, SafetyAction::kPass) << i;
  }
  rig.safety.stop("operator pressed stop");
  for (int i = 6; i <= 10; ++i) {  // the stream goes on; nothing is sent
    rig.advance_ms(10.0);
    rig.fresh();
    const SafetyDecision d = rig.send(step(rig, i));
    EXPECT_EQ(d.action, SafetyAction::kStop) << i;
    EXPECT_EQ(d.reason, SafetyReason::kExternalStop);
    EXPECT_FALSE(d.sends());
    EXPECT_TRUE(contains(d.message, "/safety/stop from user: operator pressed stop")) << d.message;
  }
  const auto refused = rig.safety.reset();
  ASSERT_FALSE(refused.is_ok());
  EXPECT_TRUE(contains(refused.message(), "still held by user (operator pressed stop)"))
      << refused.message();
  EXPECT_TRUE(rig.safety.release("user"));
  EXPECT_EQ(rig.send(step(rig, 1)).action, SafetyAction::kStop);  // released, still latched
  ASSERT_TRUE(rig.safety.reset().is_ok());
  EXPECT_EQ(rig.send(step(rig, 1)).action, SafetyAction::kPass);
  const auto status = rig.safety.status();
  EXPECT_EQ(status.count(SafetyAction::kPass), 6u);
  EXPECT_EQ(status.count(SafetyAction::kStop), 6u);
  EXPECT_EQ(status.count(SafetyReason::kExternalStop), 6u);
  EXPECT_EQ(status.stops_latched, 1u);
  EXPECT_FALSE(status.stopped);
}

TEST(Stops, EverySourceMustRelease) {
  Rig rig;
  rig.safety.stop("user stop");
  rig.safety.stop("tracking lost mid-scan", "scan_executive");
  EXPECT_TRUE(rig.safety.release("user"));
  EXPECT_FALSE(rig.safety.release("nobody"));
  const auto refused = rig.safety.reset();
  ASSERT_FALSE(refused.is_ok());
  EXPECT_TRUE(contains(refused.message(), "scan_executive")) << refused.message();
  const auto status = rig.safety.status();
  EXPECT_TRUE(status.stopped);
  ASSERT_EQ(status.stop_sources.size(), 1u);
  EXPECT_TRUE(contains(status.summary(), "STOPPED (external_stop): /safety/stop from user"))
      << status.summary();  // the first cause is the one reported
  EXPECT_TRUE(rig.safety.release("scan_executive"));
  EXPECT_TRUE(rig.safety.reset().is_ok());
}

TEST(Stops, StopWinsOverEverythingElse) {
  Rig rig;
  rig.safety.stop("e-stop");
  rig.advance_ms(1000.0);  // all inputs stale as well: the stop is reported, not the hold
  EXPECT_EQ(rig.send(rig.measured).reason, SafetyReason::kExternalStop);
}

TEST(Stops, RobotNotEnabledOrNotHomedOrBusyHolds) {
  Rig rig;
  struct Case {
    const char* state;
    bool homed;
    bool busy;
    SafetyReason reason;
    const char* text;
  };
  const Case cases[] = {
      {"DISABLED", true, false, SafetyReason::kRobotNotEnabled, "operating_state DISABLED"},
      {"PAUSED", true, false, SafetyReason::kRobotNotEnabled, "operating_state PAUSED"},
      {"BOGUS", true, false, SafetyReason::kRobotNotEnabled, "unknown PSM operating_state 'BOGUS'"},
      {"ENABLED", false, false, SafetyReason::kRobotNotHomed, "not homed"},
      {"ENABLED", true, true, SafetyReason::kRobotBusy, "busy"},
  };
  for (const Case& c : cases) {
    rig.safety.feed_robot_state(c.state, c.homed, c.busy);
    const SafetyDecision d = rig.send(rig.measured);
    EXPECT_EQ(d.action, SafetyAction::kHold) << c.state;
    EXPECT_EQ(d.reason, c.reason) << c.state;
    EXPECT_TRUE(contains(d.message, c.text)) << d.message;
    rig.safety.feed_robot_state("ENABLED", true, false);  // holds end by themselves
    EXPECT_EQ(rig.send(rig.measured).action, SafetyAction::kPass) << c.state;
  }
  SafetySupervisor fresh;
  EXPECT_EQ(fresh.check({0, Eigen::Isometry3d::Identity()}, 0).reason,
            SafetyReason::kRobotNotEnabled);  // no operating_state yet
}

TEST(Stops, RobotFaultLatchesUntilClearedAndReset) {
  Rig rig;
  ASSERT_EQ(rig.send(rig.measured).action, SafetyAction::kPass);
  rig.safety.feed_robot_state("FAULT", true, false);
  const SafetyDecision d = rig.send(rig.measured);
  EXPECT_EQ(d.action, SafetyAction::kStop);
  EXPECT_EQ(d.reason, SafetyReason::kRobotFault);
  const auto refused = rig.safety.reset();
  ASSERT_FALSE(refused.is_ok());
  EXPECT_TRUE(contains(refused.message(), "still in FAULT")) << refused.message();
  rig.safety.feed_robot_state("DISABLED", true, false);  // FAULT cleared: still latched
  EXPECT_EQ(rig.send(rig.measured).action, SafetyAction::kStop);
  ASSERT_TRUE(rig.safety.reset().is_ok());
  EXPECT_EQ(rig.send(rig.measured).reason, SafetyReason::kRobotNotEnabled);
  rig.safety.feed_robot_state("ENABLED", true, false);
  EXPECT_EQ(rig.send(rig.measured).action, SafetyAction::kPass);
}

TEST(Stops, NanCommandStops) {
  Rig rig;
  Eigen::Isometry3d bad = rig.measured;
  bad.translation().z() = std::nan("");
  const SafetyDecision d = rig.send(bad);
  EXPECT_EQ(d.action, SafetyAction::kStop);
  EXPECT_EQ(d.reason, SafetyReason::kInvalidCommand);
  EXPECT_TRUE(contains(d.message, "not finite")) << d.message;
  EXPECT_EQ(rig.send(rig.measured).action, SafetyAction::kStop);  // latched
  ASSERT_TRUE(rig.safety.reset().is_ok());  // the cause does not persist
  EXPECT_EQ(rig.send(rig.measured).action, SafetyAction::kPass);
  Eigen::Isometry3d skew = rig.measured;
  skew.linear()(0, 1) += 0.01;  // not a rotation
  EXPECT_EQ(rig.send(skew).reason, SafetyReason::kInvalidCommand);
  Eigen::Isometry3d infinite = rig.measured;
  infinite.linear()(2, 2) = std::numeric_limits<double>::infinity();
  ASSERT_TRUE(rig.safety.reset().is_ok());
  EXPECT_EQ(rig.send(infinite).reason, SafetyReason::kInvalidCommand);
}

TEST(Stops, SummaryCarriesTheCounters) {
  Rig rig;
  ASSERT_EQ(rig.send(rig.measured).action, SafetyAction::kPass);
  Eigen::Isometry3d far = rig.measured;
  far.translation().x() += 0.01;
  ASSERT_EQ(rig.send(far).action, SafetyAction::kClamp);
  rig.safety.feed_robot_state("PAUSED", true, false);
  ASSERT_EQ(rig.send(far).action, SafetyAction::kHold);
  const std::string s = rig.safety.status().summary();
  EXPECT_EQ(s.rfind("ok | last: hold (robot_not_enabled) | checks 3, pass 1, clamp 1, hold 1, "
                    "stop 0, step_translation 1, robot_not_enabled 1", 0), 0u) << s;
}

}  // namespace
