// Oversized translation and rotation steps are clamped exactly to the bound, in the same
// direction / about the same axis; small ones pass bit for bit; the reference is the last
// command sent, or the measured pose after a pause.
#include "safety_rig.hpp"

#include <gtest/gtest.h>

namespace {

using namespace safety_test;

TEST(Steps, SmallCommandPassesUnchanged) {
  Rig rig;
  const Eigen::Isometry3d target = rig.measured * pose_mm(0.3, -0.2, 0.1, 0.7, {1, 1, 0});
  const SafetyDecision d = rig.send(target);
  ASSERT_EQ(d.action, SafetyAction::kPass) << d.message;
  EXPECT_EQ(d.reason, SafetyReason::kNone);
  ASSERT_TRUE(d.sends());
  EXPECT_TRUE(d.command->T_base_ee.matrix() == target.matrix());  // bit for bit
  EXPECT_EQ(d.command->stamp_ns, rig.now_ns);
  EXPECT_TRUE(d.message.empty());
}

TEST(Steps, TranslationClampedToBoundAlongSameDirection) {
  SafetyOptions options;
  options.max_step_mm = 1.0;
  Rig rig(options);
  const Eigen::Vector3d p0 = rig.measured.translation();
  Eigen::Isometry3d target = rig.measured;
  target.translation() += Eigen::Vector3d(3.0, 4.0, 0.0) * kMm;  // 5 mm away
  for (int step = 1; step <= 4; ++step) {
    const SafetyDecision d = rig.send(target);
    ASSERT_EQ(d.action, SafetyAction::kClamp) << d.message;
    EXPECT_EQ(d.reason, SafetyReason::kStepTranslation);
    ASSERT_EQ(d.limits.size(), 1u);
    ASSERT_TRUE(d.sends());
    // Step k of 1 mm from p0 toward (0.6, 0.8, 0): counted from the last command sent.
    const Eigen::Vector3d expected = p0 + step * Eigen::Vector3d(0.6, 0.8, 0.0) * kMm;
    EXPECT_LT((d.command->T_base_ee.translation() - expected).norm(), 1e-12) << step;
    EXPECT_TRUE(d.command->T_base_ee.linear() == target.linear());
    EXPECT_NE(d.message.find("translation step"), std::string::npos) << d.message;
  }
  const SafetyDecision last = rig.send(target);  // 1 mm left: within the bound
  EXPECT_EQ(last.action, SafetyAction::kPass) << last.message;
  EXPECT_EQ(rig.safety.status().count(SafetyReason::kStepTranslation), 4u);
}

TEST(Steps, RotationClampedToBoundAboutSameAxis) {
  SafetyOptions options;
  options.max_step_deg = 2.0;
  Rig rig(options, pose_mm(50.0, 0.0, -60.0, 35.0, {0.2, -1.0, 0.4}));
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, 3.0).normalized();
  const Eigen::Isometry3d target = rig.measured * pose_mm(0.0, 0.0, 0.0, 10.0, axis);
  const SafetyDecision d = rig.send(target);
  ASSERT_EQ(d.action, SafetyAction::kClamp) << d.message;
  EXPECT_EQ(d.reason, SafetyReason::kStepRotation);
  const Eigen::AngleAxisd relative(rig.measured.linear().transpose() *
                                  d.command->T_base_ee.linear());
  EXPECT_NEAR(relative.angle() / kDeg, 2.0, 1e-9);
  EXPECT_GT(relative.axis().dot(axis), 1.0 - 1e-12);  // same axis, same sense
  EXPECT_LT((d.command->T_base_ee.translation() - target.translation()).norm(), 1e-15);
  // Five commands reach 10 degrees; the fifth passes.
  for (int i = 0; i < 3; ++i) EXPECT_EQ(rig.send(target).action, SafetyAction::kClamp);
  EXPECT_EQ(rig.send(target).action, SafetyAction::kPass);
}

TEST(Steps, BothClampedTogether) {
  Rig rig;
  const Eigen::Isometry3d target = rig.measured * pose_mm(0.0, 0.0, 10.0, 30.0, {0, 1, 0});
  const SafetyDecision d = rig.send(target);
  ASSERT_EQ(d.action, SafetyAction::kClamp);
  ASSERT_EQ(d.limits.size(), 2u);
  EXPECT_EQ(d.limits[0], SafetyReason::kStepTranslation);
  EXPECT_EQ(d.limits[1], SafetyReason::kStepRotation);
  const Eigen::Isometry3d delta = rig.measured.inverse() * d.command->T_base_ee;
  EXPECT_NEAR(delta.translation().norm() / kMm, 1.0, 1e-9);
  EXPECT_NEAR(angle_deg(delta.linear()), 2.0, 1e-9);
}

TEST(Steps, AfterAHoldTheReferenceIsTheMeasuredPose) {
  Rig rig;
  Eigen::Isometry3d target = rig.measured;
  target.translation().x() += 5.0 * kMm;
  ASSERT_EQ(rig.send(target).action, SafetyAction::kClamp);  // sent x0 + 1 mm
  ASSERT_EQ(rig.send(target).action, SafetyAction::kClamp);  // sent x0 + 2 mm
  rig.advance_ms(300.0);  // everything stale: hold
  ASSERT_EQ(rig.send(target).action, SafetyAction::kHold);
  rig.fresh();  // the arm reports it is still at x0 (it did not follow)
  const SafetyDecision d = rig.send(target);
  ASSERT_EQ(d.action, SafetyAction::kClamp);
  EXPECT_NEAR((d.command->T_base_ee.translation() - rig.measured.translation()).x() / kMm, 1.0,
              1e-9);
}

TEST(Steps, HalfTurnIsClampedNotPassed) {
  Rig rig;
  const Eigen::Isometry3d target = rig.measured * pose_mm(0.0, 0.0, 0.0, 180.0, {1, 0, 0});
  const SafetyDecision d = rig.send(target);
  ASSERT_EQ(d.action, SafetyAction::kClamp);
  EXPECT_NEAR(angle_deg(rig.measured.linear().transpose() * d.command->T_base_ee.linear()), 2.0,
              1e-6);
}

}  // namespace
