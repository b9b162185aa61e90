// Tests of the simulated PSM: kinematics, error model, CRTK state machine, command validation,
// and the headline figure: the kinematics-only error of the default scenario vs the paper.
#include "endoscan/sim/crtk_state_machine.hpp"
#include "endoscan/sim/psm_error_model.hpp"
#include "endoscan/sim/psm_kinematics.hpp"
#include "endoscan/sim/psm_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

PsmJoints random_joints(std::mt19937& rng, const PsmKinematicsConfig& k) {
  PsmJoints q;
  for (int i = 0; i < 6; ++i) {
    std::uniform_real_distribution<double> u(k.lower_limit[i], k.upper_limit[i]);
    q[i] = u(rng);
  }
  return q;
}

double rotation_deg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg;
}

// Steps until `done`, at most `timeout_s` of sim time; returns whether `done` happened.
template <typename Done>
bool step_until(PsmSim& sim, Done done, double timeout_s, double dt_s = 0.01) {
  const int max_steps = static_cast<int>(std::ceil(timeout_s / dt_s));
  for (int i = 0; i < max_steps; ++i) {
    sim.step(dt_s);
    if (done()) return true;
  }
  return false;
}

PsmSim make_ready(const PsmSimConfig& config = {}) {
  PsmSim sim(config);
  EXPECT_TRUE(sim.state_command("enable").applied());
  EXPECT_TRUE(sim.state_command("home").applied());
  EXPECT_TRUE(step_until(sim, [&] { return sim.crtk().ready() && !sim.is_busy(); }, 5.0));
  return sim;
}

PsmSimConfig ideal_config() {
  PsmSimConfig config;
  config.error = PsmErrorModelConfig::ideal();
  return config;
}

Pose translated(const Pose& pose, const Vec3& offset_m) {
  Pose moved = pose;
  moved.translation() += offset_m;
  return moved;
}

// ---------------------------------------------------------------------------------------------
// Kinematics

/// Joint differences, the roll's taken modulo a turn: IK gives the roll in (-pi, pi], the
/// joint turns +-260 deg (PsmSim picks the equivalent nearest to where the roll is).
double joint_error(const PsmJoints& a, const PsmJoints& b) {
  PsmJoints d = a - b;
  d[3] = std::remainder(d[3], 2.0 * kPi);
  return d.cwiseAbs().maxCoeff();
}

TEST(PsmKinematics, ForwardInverseRoundTripIsExact) {
  const PsmKinematics kinematics;
  std::mt19937 rng(7);
  for (int n = 0; n < 2000; ++n) {
    const PsmJoints q = random_joints(rng, kinematics.config());
    const Pose T = kinematics.forward(q);
    const PsmIkResult ik = kinematics.inverse(T);
    ASSERT_TRUE(ik.ok) << ik.error;
    // Closed form: only floating-point rounding separates the two (1e-9 in m and rad).
    EXPECT_LT(joint_error(ik.joints, q), 1e-9) << "q = " << q.transpose();
    EXPECT_LT((kinematics.forward(ik.joints).matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(PsmKinematics, RoundTripHoldsForAMiscalibratedArm) {
  PsmKinematicsConfig config;
  config.rcm_position_m = Vec3(0.0004, -0.0003, 0.0002);
  config.joint_zero_offset << 0.002, -0.001, 0.0003, 0.03, -0.01, 0.012;
  config.insertion_scale = 1.003;
  config.wrist_offset_m += 0.0002;
  const PsmKinematics kinematics(config);
  std::mt19937 rng(8);
  for (int n = 0; n < 500; ++n) {
    PsmJoints q = random_joints(rng, config);
    q[2] = 0.03 + 0.2 * (q[2] / 0.24);  // the offsets push the very shallow end out of the limits
    const PsmIkResult ik = kinematics.inverse(kinematics.forward(q));
    ASSERT_TRUE(ik.ok) << ik.error;
    EXPECT_LT(joint_error(ik.joints, q), 1e-9);
  }
}

TEST(PsmKinematics, ConventionMatchesTheDocumentation) {
  const PsmKinematics kinematics;
  const PsmKinematicsConfig& c = kinematics.config();
  PsmJoints q = PsmJoints::Zero();
  q[2] = 0.07;
  const Pose T = kinematics.forward(q);
  // Straight wrist: the end effector lies on the shaft, which points along -z_B, and looks down it.
  const double depth = q[2] - c.insertion_offset_m + c.wrist_offset_m + c.ee_length_m;
  EXPECT_LT((T.translation() - Vec3(0, 0, -depth)).norm(), 1e-12);
  EXPECT_LT((T.linear().col(2) - Vec3(0, 0, -1)).norm(), 1e-12);
  // The RCM stays fixed: every shaft point lies on the line through the origin.
  q[0] = 0.3;
  q[1] = -0.2;
  const Vec3 tip = kinematics.forward(q).translation();
  EXPECT_NEAR(tip.normalized().dot(psm_shaft_direction(0.3, -0.2)), 1.0, 1e-12);
}

TEST(PsmKinematics, LimitsClipAndReportExcess) {
  const PsmKinematics kinematics;
  PsmJoints q;
  q << 1.7, -0.95, 0.25, 0.0, 1.0, -1.5;
  const PsmJoints excess = kinematics.limit_excess(q);
  EXPECT_NEAR(excess[0], 0.1, 1e-12);
  EXPECT_NEAR(excess[1], 0.05, 1e-12);
  EXPECT_NEAR(excess[2], 0.01, 1e-12);
  EXPECT_EQ(excess[3], 0.0);
  EXPECT_EQ(excess[4], 0.0);
  EXPECT_NEAR(excess[5], 0.1, 1e-12);
  const PsmJoints clipped = kinematics.clip_to_limits(q);
  EXPECT_EQ(clipped[0], 1.6);
  EXPECT_EQ(clipped[2], 0.24);
  EXPECT_EQ(clipped[5], -1.4);
  EXPECT_EQ(kinematics.limit_excess(clipped).maxCoeff(), 0.0);
}

TEST(PsmKinematics, BadConfigurationNamesTheField) {
  PsmKinematicsConfig config;
  config.wrist_offset_m = -0.001;
  try {
    PsmKinematics kinematics(config);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wrist_offset_m"), std::string::npos) << e.what();
  }
  PsmKinematicsConfig limits;
  limits.lower_limit[2] = 0.3;
  EXPECT_THROW(PsmKinematics{limits}, std::invalid_argument);
}

TEST(PsmKinematics, NonFinitePoseIsAnErrorNotACrash) {
  Pose T = Pose::Identity();
  T.translation().x() = std::nan("");
  const PsmIkResult ik = PsmKinematics().inverse(T);
  EXPECT_FALSE(ik.ok);
  EXPECT_FALSE(ik.error.empty());
}

// ---------------------------------------------------------------------------------------------
// CRTK state machine

TEST(CrtkStateMachine, HomeIsBusyThenHomedAndNotBusy) {
  CrtkStateMachine crtk;  // homing takes 1.5 s by default
  EXPECT_EQ(crtk.state(), CrtkState::kDisabled);
  const CrtkCommandResult home = crtk.command("home");
  EXPECT_TRUE(home.accepted);
  EXPECT_TRUE(home.changed);
  EXPECT_EQ(crtk.state(), CrtkState::kEnabled);  // home powers the arm, as on the dVRK
  EXPECT_TRUE(crtk.is_busy());
  EXPECT_FALSE(crtk.is_homed());
  EXPECT_TRUE(crtk.take_changed());
  EXPECT_FALSE(crtk.take_changed());
  EXPECT_FALSE(crtk.step(1.0, true));
  EXPECT_TRUE(crtk.is_busy());
  EXPECT_FALSE(crtk.step(1.0, false));  // time is up but the arm is not at home yet
  EXPECT_TRUE(crtk.is_busy());
  EXPECT_TRUE(crtk.step(0.01, true));
  EXPECT_FALSE(crtk.is_busy());
  EXPECT_TRUE(crtk.is_homed());
  EXPECT_TRUE(crtk.ready());
  EXPECT_TRUE(crtk.take_changed());
}

TEST(CrtkStateMachine, FaultIsLeftOnlyByDisableOrUnhome) {
  CrtkStateMachine crtk;
  crtk.command("home");
  crtk.step(2.0, true);
  ASSERT_TRUE(crtk.ready());
  EXPECT_TRUE(crtk.fault("test fault"));
  EXPECT_EQ(crtk.state(), CrtkState::kFault);
  EXPECT_EQ(crtk.fault_reason(), "test fault");
  for (const char* command : {"enable", "home", "pause", "resume", "bogus"}) {
    const CrtkCommandResult result = crtk.command(command);
    EXPECT_FALSE(result.accepted) << command;
    EXPECT_FALSE(result.changed) << command;
    EXPECT_FALSE(result.reason.empty()) << command;
    EXPECT_EQ(crtk.state(), CrtkState::kFault) << command;
  }
  EXPECT_TRUE(crtk.command("disable").accepted);
  EXPECT_EQ(crtk.state(), CrtkState::kDisabled);
  EXPECT_TRUE(crtk.is_homed());  // disable keeps the homing
  EXPECT_TRUE(crtk.fault_reason().empty());
  crtk.command("enable");
  crtk.fault("second fault");
  EXPECT_TRUE(crtk.command("unhome").accepted);
  EXPECT_EQ(crtk.state(), CrtkState::kDisabled);
  EXPECT_FALSE(crtk.is_homed());
}

TEST(CrtkStateMachine, PauseResumeAndBadCommands) {
  CrtkStateMachine crtk;
  EXPECT_FALSE(crtk.command("pause").accepted);  // DISABLED cannot pause
  EXPECT_FALSE(crtk.command("resume").accepted);
  EXPECT_FALSE(crtk.command("Enable").accepted);  // case matters on the wire
  EXPECT_TRUE(crtk.command("enable").accepted);
  EXPECT_TRUE(crtk.command("pause").accepted);
  EXPECT_EQ(crtk.state(), CrtkState::kPaused);
  EXPECT_FALSE(crtk.command("enable").accepted);
  EXPECT_FALSE(crtk.command("home").accepted);
  EXPECT_TRUE(crtk.command("resume").accepted);
  EXPECT_EQ(crtk.state(), CrtkState::kEnabled);
  const CrtkCommandResult again = crtk.command("enable");
  EXPECT_TRUE(again.accepted);
  EXPECT_FALSE(again.changed);
  EXPECT_STREQ(to_string(CrtkState::kFault), "FAULT");
}

TEST(PsmSim, MotionCommandsIgnoredUnlessEnabledAndHomed) {
  PsmSim sim(ideal_config());
  const Pose start = sim.setpoint_cp();
  const Pose goal = translated(start, Vec3(0.001, 0, 0));
  // DISABLED: ignored, no FAULT.
  EXPECT_EQ(sim.servo_cp(goal).status, PsmCommandStatus::kIgnored);
  EXPECT_EQ(sim.move_cp(goal).status, PsmCommandStatus::kIgnored);
  EXPECT_EQ(sim.operating_state(), CrtkState::kDisabled);
  // ENABLED but not homed: still ignored.
  ASSERT_TRUE(sim.state_command("enable").applied());
  const PsmCommandResult unhomed = sim.servo_cp(goal);
  EXPECT_EQ(unhomed.status, PsmCommandStatus::kIgnored);
  EXPECT_NE(unhomed.reason.find("homed"), std::string::npos) << unhomed.reason;
  // Homing: busy, ignored until it completes.
  ASSERT_TRUE(sim.state_command("home").applied());
  sim.step(0.5);
  EXPECT_TRUE(sim.is_busy());
  EXPECT_EQ(sim.servo_cp(goal).status, PsmCommandStatus::kIgnored);
  ASSERT_TRUE(step_until(sim, [&] { return sim.is_homed() && !sim.is_busy(); }, 3.0));
  EXPECT_GE(sim.time_s(), 1.5 - 1e-9);  // homing takes its configured time
  EXPECT_TRUE(sim.servo_cp(goal).applied());
  EXPECT_LT((sim.setpoint_cp().translation() - goal.translation()).norm(), 1e-9);
  EXPECT_LT((sim.setpoint_cp().translation() - start.translation()).norm(), 0.0011);
  EXPECT_EQ(sim.operating_state(), CrtkState::kEnabled);
  // Paused: ignored again.
  sim.state_command("pause");
  EXPECT_EQ(sim.servo_cp(start).status, PsmCommandStatus::kIgnored);
}

TEST(PsmSim, OperatingStateChangeFlagFollowsChanges) {
  PsmSim sim(ideal_config());
  EXPECT_FALSE(sim.take_operating_state_changed());
  sim.state_command("enable");
  EXPECT_TRUE(sim.take_operating_state_changed());
  sim.state_command("enable");
  EXPECT_FALSE(sim.take_operating_state_changed());
  sim.state_command("home");
  EXPECT_TRUE(sim.take_operating_state_changed());
  sim.step(0.5);
  EXPECT_FALSE(sim.take_operating_state_changed());
  ASSERT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 3.0));
  EXPECT_TRUE(sim.take_operating_state_changed());
  EXPECT_FALSE(sim.take_events().empty());
}

// ---------------------------------------------------------------------------------------------
// Command validation: rejected, FAULT, never applied.

void expect_rejected_and_unchanged(PsmSim& sim, const PsmCommandResult& result, const char* reason_part) {
  const Pose setpoint_before = sim.setpoint_cp();
  const Pose truth_before = sim.true_cp();
  EXPECT_EQ(result.status, PsmCommandStatus::kRejected);
  EXPECT_NE(result.reason.find(reason_part), std::string::npos) << result.reason;
  EXPECT_EQ(sim.operating_state(), CrtkState::kFault);
  EXPECT_EQ(sim.crtk().fault_reason(), result.reason);
  sim.step(0.2);
  EXPECT_TRUE(sim.setpoint_cp().isApprox(setpoint_before, 1e-12));
  EXPECT_TRUE(sim.true_cp().isApprox(truth_before, 1e-12));
  bool reported = false;
  for (const PsmEvent& event : sim.take_events()) {
    reported = reported || (event.level == PsmEvent::Level::kError && event.message == result.reason);
  }
  EXPECT_TRUE(reported);
}

TEST(PsmSim, NanSetpointFaultsAndIsNotApplied) {
  PsmSim sim = make_ready();
  const Pose before = sim.setpoint_cp();
  const Eigen::Quaterniond q(before.linear());
  const Vec3 p(before.translation().x(), std::nan(""), before.translation().z());
  expect_rejected_and_unchanged(sim, sim.servo_cp(p, Eigen::Vector4d(q.x(), q.y(), q.z(), q.w())), "NaN");
  EXPECT_TRUE(sim.setpoint_cp().isApprox(before, 1e-12));
}

TEST(PsmSim, NonUnitQuaternionFaultsAndIsNotApplied) {
  PsmSim sim = make_ready();
  const Pose before = sim.setpoint_cp();
  const Eigen::Quaterniond q(before.linear());
  const Vec3 p = translated(before, Vec3(0.0005, 0, 0)).translation();
  // Within the 1e-3 tolerance: accepted (and normalised).
  EXPECT_TRUE(sim.servo_cp(p, 1.0005 * Eigen::Vector4d(q.x(), q.y(), q.z(), q.w())).applied());
  const Pose accepted = sim.setpoint_cp();
  expect_rejected_and_unchanged(sim, sim.servo_cp(p, 1.01 * Eigen::Vector4d(q.x(), q.y(), q.z(), q.w())),
                                "quaternion norm");
  EXPECT_TRUE(sim.setpoint_cp().isApprox(accepted, 1e-12));
}

TEST(PsmSim, JumpBeyondTheLimitFaultsAndIsNotApplied) {
  PsmSim sim = make_ready();
  const Pose before = sim.setpoint_cp();
  EXPECT_TRUE(sim.servo_cp(translated(before, Vec3(0.0049, 0, 0))).applied());
  sim.step(0.2);
  const Pose moved = sim.setpoint_cp();
  expect_rejected_and_unchanged(sim, sim.servo_cp(translated(moved, Vec3(0, 0.0051, 0))), "jump");
  // Rotation jump: 11 deg about the tool axis.
  PsmSim turned = make_ready();
  Pose spun = turned.setpoint_cp();
  spun.linear() = spun.linear() * Eigen::AngleAxisd(11.0 * kDeg, Vec3::UnitZ()).toRotationMatrix();
  expect_rejected_and_unchanged(turned, turned.servo_cp(spun), "rotation jump");
}

TEST(PsmSim, JointGoalsAreClippedAndFarOutsideFaults) {
  PsmSim sim = make_ready();
  const PsmKinematics& kinematics = sim.kinematics();
  PsmJoints q = sim.setpoint_js().position;
  q[2] = 0.239;
  ASSERT_TRUE(sim.move_cp(kinematics.forward(q)).applied());
  ASSERT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 10.0));
  // 4 mm on, 3 mm past the 0.24 m insertion limit (inside the 5 mm margin): clipped to the limit.
  q[2] = 0.243;
  ASSERT_TRUE(sim.servo_cp(kinematics.forward(q)).applied());
  EXPECT_DOUBLE_EQ(sim.setpoint_js().position[2], 0.24);
  // 20 mm past: a goal far outside the limits faults, the setpoint stays.
  q[2] = 0.26;
  expect_rejected_and_unchanged(sim, sim.move_cp(kinematics.forward(q)), "joint limits");
  EXPECT_DOUBLE_EQ(sim.setpoint_js().position[2], 0.24);
}

TEST(PsmSim, TheRollTurnsThroughHalfATurnWithoutAJump) {
  PsmSim sim = make_ready();
  const PsmKinematics& kinematics = sim.kinematics();
  PsmJoints q = sim.setpoint_js().position;
  q[3] = 3.0;
  ASSERT_TRUE(sim.move_cp(kinematics.forward(q)).applied());
  ASSERT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 20.0));
  // servo_cp in 1 deg steps from 172 to 200 deg: IK alone returns -160 deg past 180 deg, a
  // whole turn from where the roll is (the tracking check would fault).
  for (int step_deg = 0; step_deg < 29; ++step_deg) {
    const double roll = 3.0 + step_deg * kPi / 180.0;
    q[3] = roll;
    ASSERT_TRUE(sim.servo_cp(kinematics.forward(q)).applied()) << roll;
    sim.step(0.01);
    ASSERT_NEAR(sim.setpoint_js().position[3], roll, 1e-6);
  }
  sim.step(0.5);
  EXPECT_EQ(sim.operating_state(), CrtkState::kEnabled);
}

TEST(PsmSim, TrackingErrorFaultsLikeTheDvrk) {
  PsmSim sim = make_ready(ideal_config());
  // Each command is within the 5 mm step limit, but 4.9 mm per ms outruns the 0.2 m/s insertion
  // rate limit: the tracking error passes 15 mm within a few steps.
  bool faulted = false;
  for (int i = 0; i < 20 && !faulted; ++i) {
    const Pose deeper = translated(sim.setpoint_cp(), 0.0049 * sim.setpoint_cp().linear().col(2));
    if (!sim.servo_cp(deeper).applied()) break;
    sim.step(0.001);
    faulted = sim.operating_state() == CrtkState::kFault;
  }
  ASSERT_TRUE(faulted);
  EXPECT_NE(sim.crtk().fault_reason().find("tracking error on outer_insertion"), std::string::npos)
      << sim.crtk().fault_reason();
}

TEST(PsmSim, MoveCpIsBusyThenArrives) {
  PsmSim sim = make_ready();
  const Pose goal = translated(sim.setpoint_cp(), Vec3(0.01, -0.008, -0.015));
  ASSERT_TRUE(sim.move_cp(goal).applied());
  EXPECT_TRUE(sim.is_busy());
  ASSERT_TRUE(step_until(sim, [&] { return !sim.is_busy(); }, 10.0));
  sim.step(0.3);  // let the servo lag settle (10 time constants)
  EXPECT_LT((sim.setpoint_cp().translation() - goal.translation()).norm(), 1e-9);
  // measured_cp = FK(measured joints): the goal up to noise (~0.01 mm) and residual lag.
  EXPECT_LT((sim.measured_cp().translation() - goal.translation()).norm(), 5e-5);
  // The true arm misses the goal: that is the error model at work (tenths of a mm).
  EXPECT_GT((sim.true_cp().translation() - goal.translation()).norm(), 1e-4);
}

TEST(PsmSim, BadStepThrows) {
  PsmSim sim;
  EXPECT_THROW(sim.step(0.0), std::invalid_argument);
  EXPECT_THROW(sim.step(-0.01), std::invalid_argument);
  EXPECT_THROW(sim.step(std::nan("")), std::invalid_argument);
  EXPECT_THROW(sim.step(2.0), std::invalid_argument);
  PsmSimConfig config;
  config.max_servo_step_m = 0.0;
  try {
    PsmSim bad(config);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_servo_step_m"), std::string::npos);
  }
}

// ---------------------------------------------------------------------------------------------
// Error model

TEST(PsmErrorModel, BacklashHoldsTheRollOnAReversalInsideTheBand) {
  PsmSimConfig config = ideal_config();
  config.error.backlash_rad[3] = 1.5 * kDeg;
  PsmSim sim = make_ready(config);
  const PsmKinematics& kinematics = sim.kinematics();
  PsmJoints q = sim.setpoint_js().position;
  auto command_roll = [&](double roll_rad) {
    q[3] = roll_rad;
    ASSERT_TRUE(sim.servo_cp(kinematics.forward(q)).applied());
    sim.step(0.5);  // ~17 servo time constants: the motor has arrived
  };
  for (int deg = 1; deg <= 5; ++deg) command_roll(deg * kDeg);
  const double roll_forward = sim.true_js().position[3];
  EXPECT_NEAR(roll_forward, 5.0 * kDeg - 0.75 * kDeg, 1e-6);  // trails by half the band
  command_roll(5.0 * kDeg - 1.0 * kDeg);  // reverse by 1 deg < 1.5 deg band
  EXPECT_NEAR(sim.measured_js().position[3], 4.0 * kDeg, 1e-6);  // the motor did reverse
  EXPECT_EQ(sim.true_js().position[3], roll_forward);               // the joint did not
  command_roll(5.0 * kDeg - 3.0 * kDeg);  // reverse past the band: the joint follows, leading by half
  EXPECT_NEAR(sim.true_js().position[3], 2.0 * kDeg + 0.75 * kDeg, 1e-6);
}

TEST(PsmErrorModel, ServoStepSettlesWithTheTimeConstant) {
  PsmSimConfig config = ideal_config();
  config.error.servo_time_constant_s = 0.04;
  PsmSim sim = make_ready(config);
  const double start = sim.measured_js().position[2];
  PsmJoints q = sim.setpoint_js().position;
  q[2] += 0.002;  // 2 mm: 0.05 m/s initial rate, under the 0.2 m/s limit
  ASSERT_TRUE(sim.servo_cp(sim.kinematics().forward(q)).applied());
  for (int i = 0; i < 40; ++i) sim.step(0.001);
  // After one time constant a first-order response has covered 1 - 1/e (exact discretisation).
  EXPECT_NEAR((sim.measured_js().position[2] - start) / 0.002, 1.0 - std::exp(-1.0), 1e-6);
  for (int i = 0; i < 80; ++i) sim.step(0.001);
  EXPECT_NEAR((sim.measured_js().position[2] - start) / 0.002, 1.0 - std::exp(-3.0), 1e-6);
}

TEST(PsmErrorModel, RateLimitCapsJointSpeed) {
  PsmSim sim = make_ready(ideal_config());
  PsmJoints q = sim.setpoint_js().position;
  q[3] += 9.0 * kDeg;  // 0.157 rad / 30 ms = 5.2 rad/s wanted, 4 rad/s allowed
  ASSERT_TRUE(sim.servo_cp(sim.kinematics().forward(q)).applied());
  sim.step(0.001);
  EXPECT_NEAR(sim.measured_js().velocity[3], 4.0, 1e-9);
}

TEST(PsmErrorModel, SameSeedSameArmOtherSeedOtherArm) {
  const PsmKinematicsConfig nominal;
  PsmErrorModelConfig config;
  PsmErrorModel a(config, nominal);
  PsmErrorModel b(config, nominal);
  config.seed = 2;
  PsmErrorModel c(config, nominal);
  PsmJoints q;
  q << 0.1, -0.1, 0.07, 0.3, 0.2, -0.2;
  for (PsmErrorModel* m : {&a, &b, &c}) {
    m->reset(q);
    m->step(q, 0.001);
  }
  EXPECT_TRUE(a.true_pose().isApprox(b.true_pose(), 1e-15));
  EXPECT_EQ(a.measured_joints(), b.measured_joints());
  EXPECT_GT((a.true_pose().translation() - c.true_pose().translation()).norm(), 1e-5);
}

TEST(PsmErrorModel, ConfigurationErrorGrowsWithInsertion) {
  PsmErrorModelConfig config = PsmErrorModelConfig::ideal();
  config.shaft_sag_rad_per_m = 0.06;
  config.gravity_direction_base = Vec3(0.0, -0.5, -std::sqrt(3.0) / 2.0);  // an oblique arm
  const PsmKinematics nominal;
  PsmErrorModel model(config, nominal.config());
  auto tip_error_m = [&](double insertion_m) {
    PsmJoints q;
    q << 0.2, 0.3, insertion_m, 0.0, 0.0, 0.0;
    model.reset(q);
    return (model.true_pose().translation() - nominal.forward(q).translation()).norm();
  };
  const double shallow = tip_error_m(0.05);
  const double deep = tip_error_m(0.15);
  EXPECT_GT(shallow, 0.0);
  // Sag ~ depth^2: (0.1534 / 0.0534)^2 = 8.3 for these depths; require at least 5x.
  EXPECT_GT(deep, 5.0 * shallow);
}

TEST(PsmErrorModel, MeasuredIsNominalKinematicsOfMeasuredJoints) {
  PsmSim sim = make_ready();
  const Pose expected = sim.kinematics().forward(sim.measured_js().position);
  EXPECT_TRUE(sim.measured_cp().isApprox(expected, 1e-15));
  EXPECT_TRUE(sim.true_cp().isApprox(sim.error_model().true_pose(), 1e-15));
}

// ---------------------------------------------------------------------------------------------
// The number that matters: kinematics-only trajectory following, default scenario.

TEST(KinematicsOnly, DefaultScenarioErrsLikeThePaper) {
  const PsmSimConfig config;  // the default scenario
  const auto specs = default_kinematics_only_trials(10);
  ASSERT_EQ(specs.size(), 10u);
  double sum_trans = 0.0;
  double sum_rot = 0.0;
  std::printf("| trial | waypoints | trans mean (mm) | trans std (mm) | rot mean (deg) | rot std (deg) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const KinematicsOnlyTrialSpec& spec : specs) {
    const KinematicsOnlyTrial trial =
        run_kinematics_only_trial(config, spec.T_base_start, spec.trajectory_in_base, spec.speed_m_s, spec.seed);
    ASSERT_TRUE(trial.ok) << spec.name << ": " << trial.error;
    ASSERT_EQ(trial.translation_error_mm.size(), spec.trajectory_in_base.size());
    std::printf("| %s | %zu | %.3f | %.3f | %.2f | %.2f |\n", spec.name.c_str(), spec.trajectory_in_base.size(),
                trial.translation_mean_mm, trial.translation_std_mm, trial.rotation_mean_deg, trial.rotation_std_deg);
    // The paper's per-trial range (Zhang et al., kinematics-only mode KM).
    EXPECT_GE(trial.translation_mean_mm, 0.36) << spec.name;
    EXPECT_LE(trial.translation_mean_mm, 0.92) << spec.name;
    // The error varies along the path (configuration, backlash, lag), but is not noise-dominated.
    EXPECT_GT(trial.translation_std_mm, 0.01) << spec.name;
    EXPECT_LT(trial.translation_std_mm, 0.5 * trial.translation_mean_mm) << spec.name;
    sum_trans += trial.translation_mean_mm;
    sum_rot += trial.rotation_mean_deg;
  }
  const double mean_trans = sum_trans / 10.0;
  const double mean_rot = sum_rot / 10.0;
  std::printf("| all | | %.3f | | %.2f | |\n", mean_trans, mean_rot);
  // The paper: 0.63 mm and 3.6 deg on average; the brief's tolerances (+-0.15 mm, +-1 deg).
  EXPECT_NEAR(mean_trans, 0.63, 0.15);
  EXPECT_NEAR(mean_rot, 3.6, 1.0);
}

TEST(KinematicsOnly, AnIdealArmFollowsWithOnlyServoLag) {
  const auto specs = default_kinematics_only_trials(1);
  const KinematicsOnlyTrial trial = run_kinematics_only_trial(
      ideal_config(), specs[0].T_base_start, specs[0].trajectory_in_base, specs[0].speed_m_s, specs[0].seed);
  ASSERT_TRUE(trial.ok) << trial.error;
  // Following error only: 2 mm/s x 30 ms = 0.06 mm at most; rotation at most a small fraction of a degree.
  EXPECT_LT(trial.translation_mean_mm, 0.07);
  EXPECT_LT(trial.rotation_mean_deg, 0.2);
}

TEST(KinematicsOnly, BadTrialInputThrows) {
  const PsmSimConfig config;
  const Pose start = PsmKinematics().forward((PsmJoints() << 0, 0, 0.07, 0, 0, 0).finished());
  EXPECT_THROW(run_kinematics_only_trial(config, start, {}, 0.002, 1), std::invalid_argument);
  EXPECT_THROW(run_kinematics_only_trial(config, start, {start}, 0.0, 1), std::invalid_argument);
  Pose bad = start;
  bad.translation().z() = std::nan("");
  EXPECT_THROW(run_kinematics_only_trial(config, start, {bad}, 0.002, 1), std::invalid_argument);
}

TEST(KinematicsOnly, TrialsStartAt60To80MmBelowTheRcm) {
  for (const KinematicsOnlyTrialSpec& spec : default_kinematics_only_trials(10)) {
    const double depth_mm = -spec.trajectory_in_base.back().translation().z() * 1e3;
    EXPECT_GT(depth_mm, 58.0) << spec.name;  // the local scan spans +-1 mm around the region
    EXPECT_LT(depth_mm, 82.0) << spec.name;
    EXPECT_GT((spec.T_base_start.translation() - spec.trajectory_in_base.back().translation()).norm(), 0.02);
    EXPECT_GT(rotation_deg(spec.T_base_start, spec.trajectory_in_base.back()), 10.0);
  }
}

}  // namespace
}  // namespace endoscan::sim
