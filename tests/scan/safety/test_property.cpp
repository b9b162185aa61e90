// Property: 10 000 seeded random commands (small moves, jumps of up to 30 mm, rotations up to
// 180 deg, targets outside the box and deep below a tilted surface), with the arm one command
// behind and occasional stale inputs. No command that is passed or clamped ever breaks the
// step, box or penetration limit; each limit is exercised.
#include "safety_rig.hpp"

#include <gtest/gtest.h>

#include <random>

namespace {

using namespace safety_test;

struct Limits {
  double step_m;
  double step_deg;
  Eigen::Isometry3d T_box_base;
  Eigen::Vector3d half_m;
  Eigen::Vector3d surface_m;
  Eigen::Vector3d normal;
  double depth_m;
  Eigen::Vector3d tip_E;
};

/// Largest violation of any limit, m (rotation counted as 1 mm per degree over).
double violation(const Limits& L, const Eigen::Isometry3d& ref, const Eigen::Isometry3d& sent) {
  const double step = (sent.translation() - ref.translation()).norm() - L.step_m;
  const double rot = (angle_deg(ref.linear().transpose() * sent.linear()) - L.step_deg) * kMm;
  const Eigen::Vector3d tip = sent * L.tip_E;
  const double box = ((L.T_box_base * tip).cwiseAbs() - L.half_m).maxCoeff();
  const double depth = L.normal.dot(tip - L.surface_m) - L.depth_m;
  return std::max({step, rot, box, depth});
}

TEST(Property, NoSentCommandBreaksALimit) {
  std::mt19937 rng(20240607);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto random_axis = [&] {
    return Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
  };

  SafetyOptions options;
  options.max_step_mm = 0.5;
  options.max_step_deg = 3.0;
  options.max_penetration_mm = 1.0;
  options.T_ee_tip = pose_mm(1.0, -2.0, 15.0, 10.0, {1, 0, 0});
  SafetyRegion region;
  region.T_base_box = pose_mm(100.0, 20.0, -80.0, 25.0, {0.3, 0.1, 1.0});
  region.half_extents_mm = Eigen::Vector3d(6.0, 4.0, 3.0);
  region.inward_normal = region.T_base_box.linear() * Eigen::Vector3d(0.35, -0.25, 1.0);
  region.surface_point_m = region.T_base_box * Eigen::Vector3d(0.0, 0.0, 0.5 * kMm);
  const Limits L{options.max_step_mm * kMm, options.max_step_deg,
                 region.T_base_box.inverse(), region.half_extents_mm * kMm,
                 region.surface_point_m, region.inward_normal.normalized(),
                 options.max_penetration_mm * kMm, options.T_ee_tip.translation()};

  // Start with the tip at the box centre (above the depth limit).
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.translation() = region.T_base_box.translation() - options.T_ee_tip.translation();
  Rig rig(options, start);
  ASSERT_TRUE(rig.safety.set_region(region).is_ok());

  Eigen::Isometry3d reference = start;  // what the supervisor measures steps from
  Eigen::Isometry3d arm = start;        // where the arm is (one command behind)
  double worst_m = -1.0;
  int sent = 0;
  for (int i = 0; i < 10000; ++i) {
    rig.advance_ms(10.0);
    const bool stale = unit(rng) < 0.01;  // now and then the pose is 160 ms old: a hold
    if (stale) {
      rig.advance_ms(150.0);
    } else {
      rig.safety.feed_pose(rig.now_ns);
    }
    rig.safety.feed_tracking(true, rig.now_ns);
    ASSERT_TRUE(rig.safety.feed_measured_cp(arm, rig.now_ns).is_ok());
    const double kind = unit(rng);
    const double reach_mm = kind < 0.6 ? 0.4 : (kind < 0.9 ? 3.0 : 30.0);
    const double turn_deg = kind < 0.6 ? 2.0 : (kind < 0.9 ? 20.0 : 180.0);
    Eigen::Isometry3d target = reference;
    target.translation() += random_axis() * reach_mm * kMm * unit(rng);
    target.linear() = Eigen::AngleAxisd(turn_deg * kDeg * unit(rng), random_axis()) *
                      reference.linear();
    const SafetyDecision d = rig.send(target);
    if (d.sends()) {
      worst_m = std::max(worst_m, violation(L, reference, d.command->T_base_ee));
      ASSERT_LE(violation(L, reference, d.command->T_base_ee), 1e-9) << i << ": " << d.message;
      arm = reference;  // the arm reaches the previous command as this one goes out
      reference = d.command->T_base_ee;
      ++sent;
    } else {
      ASSERT_NE(d.action, SafetyAction::kStop) << d.message;
      reference = arm;  // after a hold the supervisor measures from the arm
    }
  }
  const auto status = rig.safety.status();
  std::printf("sent %d of 10000 (pass %llu, clamp %llu, hold %llu); clamps: step %llu, "
              "rotation %llu, box %llu, depth %llu; no feasible step %llu; worst %.3g m\n",
              sent, static_cast<unsigned long long>(status.count(SafetyAction::kPass)),
              static_cast<unsigned long long>(status.count(SafetyAction::kClamp)),
              static_cast<unsigned long long>(status.count(SafetyAction::kHold)),
              static_cast<unsigned long long>(status.count(SafetyReason::kStepTranslation)),
              static_cast<unsigned long long>(status.count(SafetyReason::kStepRotation)),
              static_cast<unsigned long long>(status.count(SafetyReason::kWorkspace)),
              static_cast<unsigned long long>(status.count(SafetyReason::kPenetration)),
              static_cast<unsigned long long>(status.count(SafetyReason::kNoFeasibleStep)),
              worst_m);
  EXPECT_GT(status.count(SafetyAction::kPass), 1000u);
  EXPECT_GT(status.count(SafetyReason::kStepTranslation), 500u);
  EXPECT_GT(status.count(SafetyReason::kStepRotation), 500u);
  EXPECT_GT(status.count(SafetyReason::kWorkspace), 200u);
  EXPECT_GT(status.count(SafetyReason::kPenetration), 200u);
  EXPECT_GT(status.count(SafetyReason::kStalePose), 50u);
  EXPECT_EQ(status.count(SafetyReason::kNoFeasibleStep), 0u);  // the reference stays allowed
  EXPECT_EQ(sent + status.count(SafetyReason::kStalePose), 10000u);
}

}  // namespace
