// The simulated divot (hand-guided pivot): with the tip seated, move_cp orientations turn the
// tool about the TRUE tip, whatever the arm's kinematic errors; without it, the true tip wanders.
#include "endoscan/sim/divot_constraint.hpp"
#include "endoscan/sim/psm_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const Vec3 kTipInEe(0.0, 0.0, 0.004);  // the scenario's probe tip, 4 mm beyond E

template <typename Done>
bool step_until(PsmSim& sim, Done done, double timeout_s, double dt_s = 0.01) {
  const int max_steps = static_cast<int>(std::ceil(timeout_s / dt_s));
  for (int i = 0; i < max_steps; ++i) {
    sim.step(dt_s);
    if (done()) return true;
  }
  return false;
}

// An arm with the default error model, enabled, homed and moved to a calibration-like pose.
PsmSim make_posed(std::uint32_t seed = 3) {
  PsmSimConfig config;
  config.error.seed = seed;
  PsmSim sim(config);
  EXPECT_TRUE(sim.state_command("enable").applied());
  EXPECT_TRUE(sim.state_command("home").applied());
  EXPECT_TRUE(step_until(sim, [&] { return sim.crtk().ready() && !sim.is_busy(); }, 10.0));
  Pose start = sim.setpoint_cp();
  start.translation() += Vec3(0.004, -0.003, -0.012);
  EXPECT_TRUE(sim.move_cp(start).applied());
  EXPECT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 10.0));
  return sim;
}

// Pivot goals about the nominal tip of `centre`: tilts of 20 deg about six axes, rolls of 25 deg.
std::vector<Pose> pivot_goals(const Pose& centre) {
  std::vector<Pose> goals;
  const Vec3 tip = centre * kTipInEe;
  for (int i = 0; i < 6; ++i) {
    const Vec3 axis = centre.linear() * Vec3(std::cos(i * kPi / 3.0), std::sin(i * kPi / 3.0), 0.0);
    Pose goal = Pose::Identity();
    goal.linear() = Eigen::AngleAxisd(20.0 * kDeg, axis) * centre.linear() *
                    Eigen::AngleAxisd((i % 2 == 0 ? 25.0 : -25.0) * kDeg, Vec3::UnitZ());
    goal.translation() = tip - goal.linear() * kTipInEe;
    goals.push_back(goal);
  }
  return goals;
}

double true_tip_spread_m(PsmSim& sim, const std::vector<Pose>& goals, const Vec3& reference) {
  double worst = 0.0;
  for (const Pose& goal : goals) {
    EXPECT_TRUE(sim.move_cp(goal).applied());
    EXPECT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 20.0));
    sim.step(0.4);  // the calibration's settle time
    worst = std::max(worst, ((sim.true_cp() * kTipInEe) - reference).norm());
  }
  return worst;
}

TEST(Divot, WithoutItTheTrueTipWandersByTenthsOfAMillimetre) {
  PsmSim sim = make_posed();
  const Vec3 start_tip = sim.true_cp() * kTipInEe;
  EXPECT_GT(true_tip_spread_m(sim, pivot_goals(sim.setpoint_cp()), start_tip), 2e-4);
}

TEST(Divot, SeatedTheTrueTipStaysPutWithinAMicrometre) {
  for (const std::uint32_t seed : {1U, 3U, 7U}) {
    PsmSim sim = make_posed(seed);
    const Vec3 start_tip = sim.true_cp() * kTipInEe;
    ASSERT_TRUE(sim.engage_divot(kTipInEe).applied());
    EXPECT_TRUE(sim.divot_engaged());
    EXPECT_LT((sim.divot_tip_error_m()), 1e-9);
    const Pose centre = sim.setpoint_cp();
    EXPECT_LT(true_tip_spread_m(sim, pivot_goals(centre), start_tip), 1e-6) << "seed " << seed;
  }
}

TEST(Divot, OrientationIsTheGoalsAndMeasuredCpKeepsTheKinematicErrors) {
  PsmSim sim = make_posed();
  ASSERT_TRUE(sim.engage_divot(kTipInEe).applied());
  const Pose centre = sim.setpoint_cp();
  const Vec3 nominal_tip_start = sim.measured_cp() * kTipInEe;
  double nominal_tip_moved_m = 0.0;
  for (const Pose& goal : pivot_goals(centre)) {
    // The goal's position is ignored (only the rotation is the user's): send it 5 mm off.
    Pose off = goal;
    off.translation() += Vec3(0.005, 0.0, 0.0);
    ASSERT_TRUE(sim.move_cp(off).applied());
    ASSERT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 20.0));
    sim.step(0.4);
    const Eigen::AngleAxisd turn(goal.linear().transpose() * sim.setpoint_cp().linear());
    EXPECT_LT(turn.angle(), 1e-6);  // the nominal rotation is the goal's
    EXPECT_LT(sim.divot_tip_error_m(), 1e-6);
    nominal_tip_moved_m = std::max(nominal_tip_moved_m, ((sim.measured_cp() * kTipInEe) - nominal_tip_start).norm());
  }
  // measured_cp is the nominal FK: where the true tip holds still, the nominal tip moves.
  EXPECT_GT(nominal_tip_moved_m, 1e-4);
  EXPECT_LT(nominal_tip_moved_m, 3e-3);
}

TEST(Divot, OnlyWhenReadyAndLiftedByHomeOrFault) {
  PsmSim idle;
  EXPECT_EQ(idle.engage_divot(kTipInEe).status, PsmCommandStatus::kIgnored);
  PsmSim sim = make_posed();
  EXPECT_EQ(sim.engage_divot(Vec3(0.0, 0.0, 0.5)).status, PsmCommandStatus::kIgnored);
  EXPECT_FALSE(sim.divot_engaged());
  ASSERT_TRUE(sim.engage_divot(kTipInEe).applied());
  ASSERT_TRUE(sim.state_command("home").applied());
  EXPECT_FALSE(sim.divot_engaged());
  ASSERT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 20.0));
  ASSERT_TRUE(sim.engage_divot(kTipInEe).applied());
  EXPECT_EQ(sim.servo_cp(Vec3(0.0, 0.0, 0.0), Eigen::Vector4d(0.0, 0.0, 0.0, 2.0)).status,
            PsmCommandStatus::kRejected);
  sim.step(0.01);
  EXPECT_FALSE(sim.divot_engaged());
  sim.release_divot();  // no-op when not engaged
}

TEST(Divot, BadGainNamesTheField) {
  PsmSimConfig config;
  config.divot_gain_per_s = 0.0;
  try {
    PsmSim sim(config);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("divot_gain_per_s"), std::string::npos);
  }
}

TEST(DivotConstraint, FirstGoalIsTheSetpointAndPushMovesItAgainstTheStray) {
  Pose nominal = Pose::Identity();
  nominal.translation() = Vec3(0.01, 0.02, -0.06);
  Pose truth = nominal;
  truth.translation() += Vec3(0.0003, 0.0, 0.0);
  DivotConstraint divot(truth, nominal, kTipInEe, 10.0);
  EXPECT_LT((divot.nominal_goal(nominal.linear()).translation() - nominal.translation()).norm(), 1e-12);
  Pose strayed = truth;
  strayed.translation() += Vec3(0.0, 0.0001, 0.0);
  EXPECT_NEAR(divot.tip_error_m(strayed), 1e-4, 1e-12);
  divot.push(strayed, 0.1);  // gain 10/s for 0.1 s: the whole stray, once
  EXPECT_NEAR((divot.nominal_goal(nominal.linear()).translation() - nominal.translation()).y(), -1e-4, 1e-12);
}

}  // namespace
}  // namespace endoscan::sim
