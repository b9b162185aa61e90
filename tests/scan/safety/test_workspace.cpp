// The workspace box and the penetration limit act on the tool tip (T_B^E T_E^D): a command
// outside the box is clamped onto it (or held), one too deep below a tilted surface is
// lifted along the normal onto the limit; a reference outside can only move back in.
#include "safety_rig.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

using namespace safety_test;
using endoscan::scan::BoxPolicy;

/// A box rotated 30 deg about z, 5 x 4 x 3 mm half extents, around (100, 20, -80) mm; the
/// probe tip 15 mm along z_E. The surface is far below (depth inactive) unless set.
struct WorkspaceRig {
  explicit WorkspaceRig(BoxPolicy policy = BoxPolicy::kClamp) {
    options.max_step_mm = 20.0;  // only the box acts
    options.T_ee_tip = pose_mm(0.0, 0.0, 15.0);
    options.outside_box = policy;
    region.id = "r1";
    region.T_base_box = pose_mm(100.0, 20.0, -80.0, 30.0);
    region.half_extents_mm = Eigen::Vector3d(5.0, 4.0, 3.0);
    region.surface_point_m = Eigen::Vector3d(0.1, 0.02, 0.0);  // 80 mm below the box centre
    region.inward_normal = Eigen::Vector3d::UnitZ();
  }
  /// The end-effector pose whose tip is at box coordinates q (mm), identity rotation.
  Eigen::Isometry3d ee_for_box_mm(double x, double y, double z) const {
    const Eigen::Vector3d tip = region.T_base_box * (Eigen::Vector3d(x, y, z) * kMm);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = tip - options.T_ee_tip.translation();
    return T;
  }
  Eigen::Vector3d box_mm(const Eigen::Isometry3d& T_base_ee) const {
    return region.T_base_box.inverse() * (T_base_ee * options.T_ee_tip.translation()) / kMm;
  }
  SafetyOptions options;
  SafetyRegion region;
};

TEST(Workspace, OutsideTheBoxClampedOntoTheWall) {
  WorkspaceRig w;
  Rig rig(w.options, w.ee_for_box_mm(1.0, 1.0, 0.0));
  ASSERT_TRUE(rig.safety.set_region(w.region).is_ok());
  const SafetyDecision d = rig.send(w.ee_for_box_mm(8.0, -2.0, 1.0));  // 3 mm beyond +x
  ASSERT_EQ(d.action, SafetyAction::kClamp) << d.message;
  EXPECT_EQ(d.reason, SafetyReason::kWorkspace);
  EXPECT_NE(d.message.find("3.000 mm outside the box of 'r1'"), std::string::npos) << d.message;
  const Eigen::Vector3d q = w.box_mm(d.command->T_base_ee);
  EXPECT_NEAR(q.x(), 5.0, 1e-9);  // on the wall, the other coordinates kept (projection)
  EXPECT_NEAR(q.y(), -2.0, 1e-9);
  EXPECT_NEAR(q.z(), 1.0, 1e-9);
  // Outside on a corner: onto the corner.
  const Eigen::Vector3d c = w.box_mm(rig.send(w.ee_for_box_mm(-9.0, 7.0, -6.0)).command->T_base_ee);
  EXPECT_LT((c - Eigen::Vector3d(-5.0, 4.0, -3.0)).norm(), 1e-9);
  EXPECT_EQ(rig.safety.status().count(SafetyReason::kWorkspace), 2u);
}

TEST(Workspace, InsideTheBoxPasses) {
  WorkspaceRig w;
  Rig rig(w.options, w.ee_for_box_mm(0.0, 0.0, 0.0));
  ASSERT_TRUE(rig.safety.set_region(w.region).is_ok());
  EXPECT_EQ(rig.send(w.ee_for_box_mm(4.9, -3.9, 2.9)).action, SafetyAction::kPass);
  // Without the region the same outside command passes (only the steps apply).
  rig.safety.clear_region();
  EXPECT_EQ(rig.send(w.ee_for_box_mm(12.0, 0.0, 0.0)).action, SafetyAction::kPass);
}

TEST(Workspace, HoldPolicySendsNothing) {
  WorkspaceRig w(BoxPolicy::kHold);
  Rig rig(w.options, w.ee_for_box_mm(0.0, 0.0, 0.0));
  ASSERT_TRUE(rig.safety.set_region(w.region).is_ok());
  const SafetyDecision d = rig.send(w.ee_for_box_mm(0.0, 4.5, 0.0));
  EXPECT_EQ(d.action, SafetyAction::kHold);
  EXPECT_EQ(d.reason, SafetyReason::kWorkspace);
  EXPECT_FALSE(d.sends());
  EXPECT_EQ(rig.send(w.ee_for_box_mm(0.0, 3.5, 0.0)).action, SafetyAction::kPass);
}

TEST(Workspace, PenetrationLimitOnATiltedSurface) {
  SafetyOptions options;
  options.max_step_mm = 20.0;
  options.max_penetration_mm = 1.0;
  options.T_ee_tip = pose_mm(0.0, 0.0, 15.0);
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  const Eigen::Vector3d s(0.1, 0.02, -0.08);
  SafetyRegion region;
  region.T_base_box.translation() = s;
  region.half_extents_mm = Eigen::Vector3d::Constant(200.0);  // the box does not act
  region.surface_point_m = s;
  region.inward_normal = n * 7.0;  // normalised on use
  const Eigen::Vector3d tangent = n.cross(Eigen::Vector3d::UnitX()).normalized();
  const auto ee_with_tip = [&](const Eigen::Vector3d& tip) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = tip - options.T_ee_tip.translation();
    return T;
  };
  Rig rig(options, ee_with_tip(s - 2.0 * kMm * n));  // 2 mm above the surface
  ASSERT_TRUE(rig.safety.set_region(region).is_ok());
  const Eigen::Vector3d goal_tip = s + 3.0 * kMm * n + 2.0 * kMm * tangent;  // 3 mm deep
  const SafetyDecision d = rig.send(ee_with_tip(goal_tip));
  ASSERT_EQ(d.action, SafetyAction::kClamp) << d.message;
  EXPECT_EQ(d.reason, SafetyReason::kPenetration);
  EXPECT_NE(d.message.find("2.000 mm deeper"), std::string::npos) << d.message;
  const Eigen::Vector3d tip = d.command->T_base_ee * options.T_ee_tip.translation();
  EXPECT_NEAR(n.dot(tip - s) / kMm, 1.0, 1e-9);  // exactly at the limit
  // Lifted along the normal: the tangential position is kept (it keeps scanning).
  EXPECT_LT((tip - (s + 1.0 * kMm * n + 2.0 * kMm * tangent)).norm(), 1e-12);
  // 0.9 mm deep passes.
  EXPECT_EQ(rig.send(ee_with_tip(s + 0.9 * kMm * n)).action, SafetyAction::kPass);
}

TEST(Workspace, RotationMovesTheTipAndIsChecked) {
  // Rotating the end-effector about its origin swings the 15 mm tip: the box sees the tip.
  WorkspaceRig w;
  w.options.max_step_deg = 45.0;
  Rig rig(w.options, w.ee_for_box_mm(0.0, 0.0, 0.0));
  ASSERT_TRUE(rig.safety.set_region(w.region).is_ok());
  Eigen::Isometry3d target = rig.measured;
  target.linear() = Eigen::AngleAxisd(30.0 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const SafetyDecision d = rig.send(target);  // the tip would swing 7.5 mm sideways
  ASSERT_EQ(d.action, SafetyAction::kClamp) << d.message;
  EXPECT_EQ(d.reason, SafetyReason::kWorkspace);
  EXPECT_TRUE(d.command->T_base_ee.linear().isApprox(target.linear(), 1e-15));
  const Eigen::Vector3d q = w.box_mm(d.command->T_base_ee);
  EXPECT_LE(q.cwiseAbs().maxCoeff(), 5.0 + 1e-9);
  EXPECT_NEAR(std::abs(q.y()), 4.0, 1e-9);
}

TEST(Workspace, TurnAtTheDepthLimitIsCutNotHeld) {
  // The tip rests at the depth limit with the tool tilted 30 deg; turning back toward upright
  // by 5 deg would swing the 15 mm tip 0.60 mm deeper, more than a 0.2 mm step can lift it.
  // The turn is cut to where the swing is exactly one step: 30 - acos(cos 30 + 0.2 / 15) deg.
  SafetyOptions options;
  options.max_step_mm = 0.2;
  options.max_step_deg = 5.0;
  options.max_penetration_mm = 1.0;
  options.T_ee_tip = pose_mm(0.0, 0.0, 15.0);
  SafetyRegion region;
  region.half_extents_mm = Eigen::Vector3d::Constant(200.0);  // surface z = 0, normal +z
  Eigen::Isometry3d ref = pose_mm(0.0, 0.0, 0.0, 30.0, {1, 0, 0});
  ref.translation() =
      Eigen::Vector3d(0.0, 0.0, 1.0 * kMm) - ref.linear() * Eigen::Vector3d(0, 0, 15 * kMm);
  Rig rig(options, ref);
  ASSERT_TRUE(rig.safety.set_region(region).is_ok());
  Eigen::Isometry3d target = ref;
  target.linear() = Eigen::AngleAxisd(25.0 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const SafetyDecision d = rig.send(target);
  ASSERT_EQ(d.action, SafetyAction::kClamp) << d.message;
  EXPECT_NE(std::find(d.limits.begin(), d.limits.end(), SafetyReason::kStepRotation),
            d.limits.end());
  EXPECT_NE(d.message.find("rotation cut to"), std::string::npos) << d.message;
  const double expected_deg = 30.0 - std::acos(std::cos(30.0 * kDeg) + 0.2 / 15.0) / kDeg;
  EXPECT_NEAR(angle_deg(ref.linear().transpose() * d.command->T_base_ee.linear()), expected_deg,
              1e-6);
  const Eigen::Vector3d tip = d.command->T_base_ee * options.T_ee_tip.translation();
  EXPECT_LE(tip.z(), 1.0 * kMm + 1e-9);
  EXPECT_LE((d.command->T_base_ee.translation() - ref.translation()).norm(), 0.2 * kMm + 1e-12);
}

TEST(Workspace, ReferenceOutsideMovesBackInOrHolds) {
  WorkspaceRig w;
  w.options.max_step_mm = 1.0;
  Rig far(w.options, w.ee_for_box_mm(50.0, 0.0, 0.0));  // 45 mm outside
  ASSERT_TRUE(far.safety.set_region(w.region).is_ok());
  const SafetyDecision held = far.send(w.ee_for_box_mm(0.0, 0.0, 0.0));
  EXPECT_EQ(held.action, SafetyAction::kHold);
  EXPECT_EQ(held.reason, SafetyReason::kNoFeasibleStep);
  Rig near(w.options, w.ee_for_box_mm(5.5, 0.0, 0.0));  // 0.5 mm outside
  ASSERT_TRUE(near.safety.set_region(w.region).is_ok());
  const SafetyDecision in = near.send(w.ee_for_box_mm(0.0, 0.0, 0.0));
  ASSERT_EQ(in.action, SafetyAction::kClamp) << in.message;
  EXPECT_NEAR(w.box_mm(in.command->T_base_ee).x(), 4.5, 1e-9);
}

TEST(Workspace, BoxEntirelyTooDeepIsRejected) {
  SafetyOptions options;
  options.max_penetration_mm = 1.0;
  SafetySupervisor safety;
  ASSERT_TRUE(safety.configure(options).is_ok());
  SafetyRegion region;
  region.id = "r2";
  region.T_base_box = pose_mm(0.0, 0.0, 20.0);  // box top 10 mm below the surface at z = 0
  region.half_extents_mm = Eigen::Vector3d::Constant(10.0);
  const auto s = safety.set_region(region);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("whole box lies deeper"), std::string::npos) << s.message();
  region.T_base_box = pose_mm(0.0, 0.0, 10.5);  // top 0.5 mm below: allowed
  EXPECT_TRUE(safety.set_region(region).is_ok());
  options.max_penetration_mm = 0.2;  // a later limit that rules the whole box out is refused
  EXPECT_FALSE(safety.configure(options).is_ok());
  EXPECT_DOUBLE_EQ(safety.options().max_penetration_mm, 1.0);
}

}  // namespace
