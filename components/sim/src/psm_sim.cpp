#include "endoscan/sim/psm_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <stdexcept>

namespace endoscan::sim {
namespace {

// The motors count as "at home" within this of the home joints (rad, or m for insertion).
constexpr double kAtHomeTolerance = 1e-3;
constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxDivotTipOffsetM = 0.1;  // a tip farther from E than this is a unit mistake

void require(bool ok, const char* field, const char* why) {
  if (!ok) throw std::invalid_argument(std::string("PsmSimConfig.") + field + ": " + why);
}

bool positive(const PsmJoints& v) { return v.allFinite() && (v.array() > 0.0).all(); }

void validate(const PsmSimConfig& c, const PsmKinematics& k) {
  require(c.substep_s > 0.0 && c.substep_s <= 0.01, "substep_s", "must be in (0, 0.01] s");
  require(c.initial_joints.allFinite() && k.limit_excess(c.initial_joints).maxCoeff() == 0.0,
          "initial_joints", "must be finite and inside the joint limits");
  require(c.home_joints.allFinite() && k.limit_excess(c.home_joints).maxCoeff() == 0.0, "home_joints",
          "must be finite and inside the joint limits");
  require(c.max_servo_step_m > 0.0 && c.max_servo_step_m < 0.1, "max_servo_step_m", "must be in (0, 0.1) m");
  require(c.max_servo_step_rad > 0.0 && c.max_servo_step_rad < 3.2, "max_servo_step_rad", "must be in (0, 3.2) rad");
  require(c.quaternion_norm_tolerance > 0.0 && c.quaternion_norm_tolerance < 0.1, "quaternion_norm_tolerance",
          "must be in (0, 0.1)");
  require(c.joint_limit_fault_margin.allFinite() && (c.joint_limit_fault_margin.array() >= 0.0).all(),
          "joint_limit_fault_margin", "must be finite and >= 0");
  require(positive(c.tracking_error_limit), "tracking_error_limit", "must be > 0 per joint");
  require(positive(c.move_velocity), "move_velocity", "must be > 0 per joint");
  require(c.min_move_duration_s >= 0.0 && c.min_move_duration_s < 10.0, "min_move_duration_s", "must be in [0, 10) s");
  require(c.max_events >= 1, "max_events", "must be >= 1");
  require(c.divot_gain_per_s > 0.0 && c.divot_gain_per_s <= 100.0, "divot_gain_per_s", "must be in (0, 100] /s");
  require(c.divot_seated_m > 0.0 && c.divot_seated_m < 1e-3, "divot_seated_m", "must be in (0, 1e-3) m");
  require(c.divot_seat_timeout_s >= 0.0 && c.divot_seat_timeout_s < 60.0, "divot_seat_timeout_s",
          "must be in [0, 60) s");
}

std::string format(const char* pattern, double a, double b = 0.0) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), pattern, a, b);
  return buffer;
}

double quintic(double tau) { return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau)); }

double rotation_angle_rad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Quaterniond d(a.transpose() * b);
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

bool is_rotation(const Eigen::Matrix3d& r) {
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 && r.determinant() > 0.0;
}

}  // namespace

PsmSim::PsmSim(const PsmSimConfig& config)
    : config_(config),
      kinematics_(config.kinematics),
      plant_(config.error, config.kinematics),
      crtk_(config.crtk),
      setpoint_(config.initial_joints) {
  validate(config_, kinematics_);
  plant_.reset(config_.initial_joints);
  refresh_outputs();
}

PsmCommandResult PsmSim::state_command(const std::string& command) {
  const bool was_powered = crtk_.is_powered();
  const CrtkCommandResult result = crtk_.command(command);
  if (!result.accepted) {
    push_event(PsmEvent::Level::kWarning, result.reason);
    return {PsmCommandStatus::kIgnored, result.reason};
  }
  // Powering up holds where the arm is; anything that ends busy-ness ends the motion with it.
  if (!was_powered && crtk_.is_powered()) setpoint_ = plant_.motor_joints();
  if (!crtk_.is_busy()) move_.reset();
  // Homing, or leaving ENABLED, lifts the tip out of the divot (home is a joint pose, not a pivot).
  if (divot_ && (command == "home" || !crtk_.ready())) release_divot();
  if (command == "home") plan_move(config_.home_joints);
  if (result.changed) push_event(PsmEvent::Level::kStatus, "operating state: " + crtk_.describe());
  refresh_outputs();
  return {PsmCommandStatus::kApplied, {}};
}

PsmCommandResult PsmSim::servo_cp(const Vec3& position_m, const Eigen::Vector4d& quaternion_xyzw) {
  return command_pose(MotionKind::kServo, position_m, quaternion_xyzw);
}

PsmCommandResult PsmSim::move_cp(const Vec3& position_m, const Eigen::Vector4d& quaternion_xyzw) {
  return command_pose(MotionKind::kMove, position_m, quaternion_xyzw);
}

PsmCommandResult PsmSim::servo_cp(const Pose& T_base_ee) {
  if (T_base_ee.matrix().allFinite() && !is_rotation(T_base_ee.linear()) && crtk_.ready()) {
    return reject("servo_cp", "pose rotation is not orthonormal");
  }
  const Eigen::Quaterniond q(T_base_ee.linear());
  return servo_cp(Vec3(T_base_ee.translation()), Eigen::Vector4d(q.x(), q.y(), q.z(), q.w()));
}

PsmCommandResult PsmSim::move_cp(const Pose& T_base_ee) {
  if (T_base_ee.matrix().allFinite() && !is_rotation(T_base_ee.linear()) && crtk_.ready()) {
    return reject("move_cp", "pose rotation is not orthonormal");
  }
  const Eigen::Quaterniond q(T_base_ee.linear());
  return move_cp(Vec3(T_base_ee.translation()), Eigen::Vector4d(q.x(), q.y(), q.z(), q.w()));
}

std::optional<PsmCommandResult> PsmSim::check_ready(const char* what) {
  if (crtk_.ready()) return std::nullopt;
  const std::string reason =
      std::string(what) + " ignored: the arm must be ENABLED and homed (arm is " + crtk_.describe() + ")";
  push_event(PsmEvent::Level::kWarning, reason);
  return PsmCommandResult{PsmCommandStatus::kIgnored, reason};
}

std::string PsmSim::parse_pose(const Vec3& position_m, const Eigen::Vector4d& q_xyzw, Pose& pose) const {
  if (!position_m.allFinite() || !q_xyzw.allFinite()) return "pose contains NaN or infinity";
  // The raw quaternion is checked as received: a sender's normalisation bug must show, not vanish.
  const double norm = q_xyzw.norm();
  if (std::abs(norm - 1.0) > config_.quaternion_norm_tolerance) {
    return format("quaternion norm %.6f is not 1 (tolerance %g)", norm, config_.quaternion_norm_tolerance);
  }
  pose = Pose::Identity();
  pose.linear() = Eigen::Quaterniond(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]).normalized().toRotationMatrix();
  pose.translation() = position_m;
  return {};
}

PsmCommandResult PsmSim::command_pose(MotionKind kind, const Vec3& position_m, const Eigen::Vector4d& q_xyzw) {
  const char* what = kind == MotionKind::kServo ? "servo_cp" : "move_cp";
  if (auto ignored = check_ready(what)) return *ignored;
  Pose goal;
  std::string why = parse_pose(position_m, q_xyzw, goal);
  // In the divot only the rotation is the user's: the position is what keeps the tip seated.
  if (why.empty() && divot_) goal = divot_->nominal_goal(goal.linear());
  if (why.empty() && kind == MotionKind::kServo) why = check_jump(goal);
  PsmJoints q_goal;
  if (why.empty()) why = solve_goal(goal, q_goal);
  if (!why.empty()) return reject(what, why);
  if (kind == MotionKind::kServo) {
    move_.reset();  // a direct setpoint pre-empts a planned move, as on the dVRK
    setpoint_ = q_goal;
    divot_rotation_ = goal.linear();
  } else {
    plan_move(q_goal);
  }
  if (crtk_.set_motion_busy(kind == MotionKind::kMove)) {
    push_event(PsmEvent::Level::kStatus, "operating state: " + crtk_.describe());
  }
  setpoint_cp_ = kinematics_.forward(setpoint_);
  return {PsmCommandStatus::kApplied, {}};
}

std::string PsmSim::check_jump(const Pose& goal) const {
  const double jump_m = (goal.translation() - setpoint_cp_.translation()).norm();
  if (jump_m > config_.max_servo_step_m) {
    return format("jump of %.3f mm from the current setpoint exceeds the %.3f mm limit", jump_m * 1e3,
                  config_.max_servo_step_m * 1e3);
  }
  const double jump_rad = rotation_angle_rad(setpoint_cp_.linear(), goal.linear());
  if (jump_rad > config_.max_servo_step_rad) {
    return format("rotation jump of %.2f deg from the current setpoint exceeds the %.2f deg limit",
                  jump_rad * 180.0 / kPi, config_.max_servo_step_rad * 180.0 / kPi);
  }
  return {};
}

std::string PsmSim::solve_goal(const Pose& goal, PsmJoints& q) const {
  PsmIkResult ik = kinematics_.inverse(goal);
  if (!ik.ok) return ik.error;
  // The roll turns more than a full turn: of the angles equal modulo 2 pi, the dVRK follows
  // the one nearest to where it is, never a whole turn away across the branch cut.
  constexpr int kRoll = 3;
  ik.joints[kRoll] += 2.0 * kPi * std::round((setpoint_[kRoll] - ik.joints[kRoll]) / (2.0 * kPi));
  const PsmJoints excess = kinematics_.limit_excess(ik.joints);
  const PsmKinematicsConfig& k = kinematics_.config();
  for (int i = 0; i < 6; ++i) {
    if (excess[i] > config_.joint_limit_fault_margin[i]) {
      return "goal is outside the joint limits: " + PsmKinematics::joint_names()[i] +
             format(" = %.4f, limits [%.4f, ", ik.joints[i], k.lower_limit[i]) +
             format("%.4f] (fault margin %.4f)", k.upper_limit[i], config_.joint_limit_fault_margin[i]);
    }
  }
  q = kinematics_.clip_to_limits(ik.joints);
  return {};
}

PsmCommandResult PsmSim::reject(const char* what, const std::string& why) {
  const std::string reason = std::string(what) + " rejected: " + why;
  crtk_.fault(reason);
  move_.reset();
  push_event(PsmEvent::Level::kError, reason);
  return {PsmCommandStatus::kRejected, reason};
}

void PsmSim::plan_move(const PsmJoints& goal) {
  const double longest_s = ((goal - setpoint_).cwiseAbs().array() / config_.move_velocity.array()).maxCoeff();
  move_ = JointMove{setpoint_, goal, std::max(config_.min_move_duration_s, longest_s), 0.0};
  divot_seat_wait_s_ = 0.0;
}

PsmCommandResult PsmSim::engage_divot(const Vec3& tip_in_ee_m) {
  if (auto ignored = check_ready("engage_divot")) return *ignored;
  if (!tip_in_ee_m.allFinite() || tip_in_ee_m.norm() > kMaxDivotTipOffsetM) {
    const std::string reason = "engage_divot ignored: the tip must be finite and within 0.1 m of the end effector";
    push_event(PsmEvent::Level::kWarning, reason);
    return {PsmCommandStatus::kIgnored, reason};
  }
  const Pose setpoint_cp = kinematics_.forward(setpoint_);
  divot_.emplace(plant_.true_pose(), setpoint_cp, tip_in_ee_m, config_.divot_gain_per_s);
  divot_rotation_ = setpoint_cp.linear();
  const Vec3& p = divot_->point_base_m();
  push_event(PsmEvent::Level::kStatus, format("tip seated in a divot at [%.2f, %.2f, ", p.x() * 1e3, p.y() * 1e3) +
                                           format("%.2f] mm (base): goals are orientations about it", p.z() * 1e3));
  return {PsmCommandStatus::kApplied, {}};
}

void PsmSim::release_divot() {
  if (!divot_) return;
  divot_.reset();
  push_event(PsmEvent::Level::kStatus, "tip lifted out of the divot: goals are poses again");
}

double PsmSim::divot_tip_error_m() const { return divot_ ? divot_->tip_error_m(plant_.true_pose()) : 0.0; }

void PsmSim::hold_tip_in_divot(double dt_s) {
  if (!divot_ || crtk_.state() != CrtkState::kEnabled) return;
  divot_->push(plant_.true_pose(), dt_s);
  PsmJoints q;
  // Unreachable (the divot at a joint stop): keep the last setpoint, as a hand would stop there.
  if (solve_goal(divot_->nominal_goal(divot_rotation_), q).empty()) setpoint_ = q;
}

bool PsmSim::divot_seated(double dt_s) {
  if (!divot_ || divot_->tip_error_m(plant_.true_pose()) < config_.divot_seated_m) return true;
  divot_seat_wait_s_ += dt_s;
  if (divot_seat_wait_s_ < config_.divot_seat_timeout_s) return false;
  push_event(PsmEvent::Level::kWarning, format("move_cp ended with the tip %.4f mm from the divot",
                                               divot_->tip_error_m(plant_.true_pose()) * 1e3));
  return true;
}

void PsmSim::step(double dt_s) {
  if (!(dt_s > 0.0 && dt_s <= 1.0)) {
    throw std::invalid_argument(format("PsmSim::step: dt_s must be in (0, 1] s, got %g", dt_s));
  }
  const int substeps = std::max(1, static_cast<int>(std::ceil(dt_s / config_.substep_s - 1e-9)));
  for (int i = 0; i < substeps; ++i) substep(dt_s / substeps);
  time_s_ += dt_s;
  refresh_outputs();
}

void PsmSim::substep(double dt_s) {
  if (divot_ && !crtk_.ready()) release_divot();  // a fault or disable drops the tool out of the divot
  if (!crtk_.is_powered()) {
    // Unpowered, the arm stays where it is (re-enabling sets the setpoint to it, no jump).
    plant_.hold();
    return;
  }
  advance_move(dt_s);
  hold_tip_in_divot(dt_s);
  plant_.step(setpoint_, dt_s);
  check_tracking();
  const bool at_home =
      !move_ && (plant_.motor_joints() - config_.home_joints).cwiseAbs().maxCoeff() < kAtHomeTolerance;
  if (crtk_.step(dt_s, at_home)) push_event(PsmEvent::Level::kStatus, "operating state: " + crtk_.describe());
}

void PsmSim::advance_move(double dt_s) {
  if (!move_ || crtk_.state() != CrtkState::kEnabled) return;
  move_->elapsed_s += dt_s;
  const double tau = std::min(1.0, move_->elapsed_s / move_->duration_s);
  setpoint_ = move_->start + (move_->goal - move_->start) * quintic(tau);
  if (divot_) divot_rotation_ = kinematics_.forward(setpoint_).linear();
  if (tau < 1.0 || !divot_seated(dt_s)) return;
  move_.reset();
  if (crtk_.set_motion_busy(false)) push_event(PsmEvent::Level::kStatus, "operating state: " + crtk_.describe());
}

void PsmSim::check_tracking() {
  const PsmJoints error = (setpoint_ - plant_.motor_joints()).cwiseAbs();
  for (int i = 0; i < 6; ++i) {
    if (error[i] <= config_.tracking_error_limit[i]) continue;
    const std::string reason = "tracking error on " + PsmKinematics::joint_names()[i] +
                               format(": %.4f exceeds %.4f", error[i], config_.tracking_error_limit[i]);
    crtk_.fault(reason);
    move_.reset();
    push_event(PsmEvent::Level::kError, reason);
    return;
  }
}

void PsmSim::refresh_outputs() {
  measured_cp_ = kinematics_.forward(plant_.measured_joints());
  setpoint_cp_ = kinematics_.forward(setpoint_);
  true_cp_ = plant_.true_pose();
}

void PsmSim::push_event(PsmEvent::Level level, const std::string& message) {
  events_.push_back(PsmEvent{level, message});
  while (events_.size() > config_.max_events) events_.pop_front();
}

std::vector<PsmEvent> PsmSim::take_events() {
  std::vector<PsmEvent> events(events_.begin(), events_.end());
  events_.clear();
  return events;
}

PsmJointState PsmSim::joint_state(const PsmJoints& position, const PsmJoints& velocity) const {
  const auto& names = PsmKinematics::joint_names();
  return PsmJointState{std::vector<std::string>(names.begin(), names.end()), position, velocity};
}

PsmJointState PsmSim::measured_js() const {
  return joint_state(plant_.measured_joints(), plant_.motor_velocity());
}

PsmJointState PsmSim::setpoint_js() const { return joint_state(setpoint_, PsmJoints::Zero()); }

PsmJointState PsmSim::true_js() const { return joint_state(plant_.actual_joints(), plant_.motor_velocity()); }


// ---------------------------------------------------------------------------------------------
// Kinematics-only trials (the paper's mode KM).

namespace {

constexpr double kTrialControlPeriodS = 0.01;        // the servo loop sends servo_cp at 100 Hz
constexpr double kTrialMaxAngularSpeedRadS = 0.35;   // rotation speed cap along a segment
constexpr double kTrialPrepareTimeoutS = 30.0;       // enable + home + move_cp to the start

Pose interpolate(const Pose& a, const Pose& b, double t) {
  Pose pose = Pose::Identity();
  pose.translation() = (1.0 - t) * a.translation() + t * b.translation();
  pose.linear() = Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return pose;
}

bool step_until(PsmSim& sim, bool (*done)(const PsmSim&), std::string& error, const char* what) {
  const int max_ticks = static_cast<int>(kTrialPrepareTimeoutS / kTrialControlPeriodS);
  for (int tick = 0; tick < max_ticks; ++tick) {
    sim.step(kTrialControlPeriodS);
    if (sim.operating_state() == CrtkState::kFault) {
      error = std::string(what) + ": arm faulted: " + sim.crtk().fault_reason();
      return false;
    }
    if (done(sim)) return true;
  }
  error = std::string(what) + ": timed out";
  return false;
}

bool prepare_arm(PsmSim& sim, const Pose& T_base_start, std::string& error) {
  sim.state_command("enable");
  sim.state_command("home");
  if (!step_until(sim, [](const PsmSim& s) { return s.crtk().ready() && !s.is_busy(); }, error, "homing")) return false;
  const PsmCommandResult move = sim.move_cp(T_base_start);
  if (!move.applied()) {
    error = "move_cp to the start pose: " + move.reason;
    return false;
  }
  if (!step_until(sim, [](const PsmSim& s) { return !s.is_busy(); }, error, "move_cp to the start pose")) return false;
  for (int i = 0; i < 50; ++i) sim.step(kTrialControlPeriodS);  // settle 0.5 s, as before a scan
  return true;
}

bool follow_segment(PsmSim& sim, const Pose& from, const Pose& to, double speed_m_s, std::string& error) {
  const double distance_m = (to.translation() - from.translation()).norm();
  const double angle_rad = rotation_angle_rad(from.linear(), to.linear());
  const double duration_s = std::max(distance_m / speed_m_s, angle_rad / kTrialMaxAngularSpeedRadS);
  const int ticks = std::max(1, static_cast<int>(std::ceil(duration_s / kTrialControlPeriodS - 1e-9)));
  for (int j = 1; j <= ticks; ++j) {
    const PsmCommandResult result = sim.servo_cp(interpolate(from, to, static_cast<double>(j) / ticks));
    if (!result.applied()) {
      error = result.reason;
      return false;
    }
    sim.step(kTrialControlPeriodS);
  }
  if (sim.operating_state() != CrtkState::kFault) return true;
  error = "arm faulted: " + sim.crtk().fault_reason();
  return false;
}

void mean_std(const std::vector<double>& values, double& mean, double& std_dev) {
  if (values.empty()) return;
  mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  double sum_sq = 0.0;
  for (const double v : values) sum_sq += (v - mean) * (v - mean);
  std_dev = std::sqrt(sum_sq / static_cast<double>(values.size()));
}

void validate_trial(const Pose& T_base_start, const std::vector<Pose>& trajectory, double speed_m_s) {
  if (trajectory.empty()) throw std::invalid_argument("run_kinematics_only_trial: trajectory_in_base is empty");
  if (!(speed_m_s > 0.0 && speed_m_s < 1.0)) {
    throw std::invalid_argument("run_kinematics_only_trial: speed_m_s must be in (0, 1) m/s");
  }
  if (!T_base_start.matrix().allFinite() || !is_rotation(T_base_start.linear())) {
    throw std::invalid_argument("run_kinematics_only_trial: T_base_start is not a finite rigid pose");
  }
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    if (trajectory[i].matrix().allFinite() && is_rotation(trajectory[i].linear())) continue;
    throw std::invalid_argument("run_kinematics_only_trial: trajectory_in_base[" + std::to_string(i) +
                                "] is not a finite rigid pose");
  }
}

}  // namespace

KinematicsOnlyTrial run_kinematics_only_trial(const PsmSimConfig& config, const Pose& T_base_start,
                                              const std::vector<Pose>& trajectory_in_base, double speed_m_s,
                                              std::uint32_t seed) {
  validate_trial(T_base_start, trajectory_in_base, speed_m_s);
  PsmSimConfig trial_config = config;
  trial_config.error.seed = seed;
  PsmSim sim(trial_config);
  KinematicsOnlyTrial trial;
  if (!prepare_arm(sim, T_base_start, trial.error)) return trial;
  Pose previous = T_base_start;
  for (const Pose& waypoint : trajectory_in_base) {
    if (!follow_segment(sim, previous, waypoint, speed_m_s, trial.error)) return trial;
    const Pose& truth = sim.true_cp();
    trial.translation_error_mm.push_back((truth.translation() - waypoint.translation()).norm() * 1e3);
    trial.rotation_error_deg.push_back(rotation_angle_rad(waypoint.linear(), truth.linear()) * 180.0 / kPi);
    previous = waypoint;
  }
  mean_std(trial.translation_error_mm, trial.translation_mean_mm, trial.translation_std_mm);
  mean_std(trial.rotation_error_deg, trial.rotation_mean_deg, trial.rotation_std_deg);
  trial.ok = true;
  return trial;
}

// ---------------------------------------------------------------------------------------------
// The default scenario's scan trials.

namespace {

constexpr double kApproachSpacingM = 0.0005;  // global trajectory waypoints every 0.5 mm
constexpr double kLocalSpacingM = 0.0001;     // local scan waypoints every 0.1 mm
constexpr double kLocalHalfWidthM = 0.001;    // local scans 2 mm wide
constexpr double kSpiralPitchM = 0.0002;      // Archimedean spiral: 0.2 mm between turns
constexpr double kRasterLineSpacingM = 0.00025;

// Appends waypoints from `from` to `to` (exclusive of `from`), every `spacing_m` of travel.
void append_segment(std::vector<Pose>& poses, const Pose& from, const Pose& to, double spacing_m) {
  const double distance_m = (to.translation() - from.translation()).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(distance_m / spacing_m - 1e-9)));
  for (int j = 1; j <= n; ++j) poses.push_back(interpolate(from, to, static_cast<double>(j) / n));
}

Pose offset_in_plane(const Pose& centre, double u_m, double v_m) {
  Pose pose = centre;
  pose.translation() += u_m * centre.linear().col(0) + v_m * centre.linear().col(1);
  return pose;
}

void append_spiral(std::vector<Pose>& poses, const Pose& centre) {
  const double b = kSpiralPitchM / (2.0 * kPi);  // r = b * theta
  double theta = 0.0;
  while (b * theta < kLocalHalfWidthM) {
    const double r = b * theta;
    theta += kLocalSpacingM / std::sqrt(r * r + b * b);  // equal arc-length steps
    const double r_next = std::min(b * theta, kLocalHalfWidthM);
    poses.push_back(offset_in_plane(centre, r_next * std::cos(theta), r_next * std::sin(theta)));
  }
}

void append_raster(std::vector<Pose>& poses, const Pose& centre) {
  Pose current = centre;
  const int lines = static_cast<int>(std::lround(2.0 * kLocalHalfWidthM / kRasterLineSpacingM)) + 1;
  for (int line = 0; line < lines; ++line) {
    const double v = -kLocalHalfWidthM + line * kRasterLineSpacingM;
    const double u_start = line % 2 == 0 ? -kLocalHalfWidthM : kLocalHalfWidthM;
    const Pose line_start = offset_in_plane(centre, u_start, v);
    const Pose line_end = offset_in_plane(centre, -u_start, v);
    append_segment(poses, current, line_start, kLocalSpacingM);
    append_segment(poses, line_start, line_end, kLocalSpacingM);
    current = line_end;
  }
}

// A region: the tip pose at the scan centre, probe (z_E) along the inward surface normal.
Pose draw_region(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double depth_m = 0.060 + 0.020 * unit(rng);
  const double lateral_m = 0.012 * std::sqrt(unit(rng));
  const double lateral_dir = 2.0 * kPi * unit(rng);
  const double tilt = (kPi / 6.0) * unit(rng);
  const double azimuth = 2.0 * kPi * unit(rng);
  const Vec3 normal(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  Pose target = Pose::Identity();
  target.translation() = Vec3(lateral_m * std::cos(lateral_dir), lateral_m * std::sin(lateral_dir), -depth_m);
  target.linear() = rotation_aiming_z(-normal, 1.2 * (unit(rng) - 0.5));
  return target;
}

// Standby: 25 mm back along the normal, 10 mm aside, the probe turned ~20 deg away.
Pose draw_standby(std::mt19937& rng, const Pose& target) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double side_angle = 2.0 * kPi * unit(rng);
  const Vec3 side = std::cos(side_angle) * target.linear().col(0) + std::sin(side_angle) * target.linear().col(1);
  const Vec3 axis = side.cross(target.linear().col(2)).normalized();
  Pose standby = target;
  standby.translation() += -0.025 * target.linear().col(2) + 0.010 * side;
  standby.linear() = Eigen::AngleAxisd((15.0 + 10.0 * unit(rng)) * kPi / 180.0, axis) * target.linear();
  return standby;
}

bool inside_comfortable_limits(const PsmKinematics& kinematics, const std::vector<Pose>& poses) {
  for (const Pose& pose : poses) {
    const PsmIkResult ik = kinematics.inverse(pose);
    if (!ik.ok || kinematics.limit_excess(ik.joints).maxCoeff() > 0.0) return false;
    if (ik.joints.tail<2>().cwiseAbs().maxCoeff() > 1.1) return false;  // keep off the wrist stops
  }
  return true;
}

}  // namespace

std::vector<KinematicsOnlyTrialSpec> default_kinematics_only_trials(std::size_t count) {
  const PsmKinematics kinematics;
  std::vector<KinematicsOnlyTrialSpec> specs;
  for (std::size_t i = 0; i < count; ++i) {
    std::mt19937 rng(static_cast<std::uint32_t>(1000 + i));
    KinematicsOnlyTrialSpec spec;
    do {
      const Pose target = draw_region(rng);
      spec.T_base_start = draw_standby(rng, target);
      spec.trajectory_in_base.clear();
      append_segment(spec.trajectory_in_base, spec.T_base_start, target, kApproachSpacingM);
      if (i % 2 == 0) append_spiral(spec.trajectory_in_base, target);
      else append_raster(spec.trajectory_in_base, target);
    } while (!inside_comfortable_limits(kinematics, spec.trajectory_in_base));
    spec.name = "region " + std::to_string(i + 1) + (i % 2 == 0 ? " (spiral)" : " (raster)");
    spec.seed = static_cast<std::uint32_t>(i + 1);
    specs.push_back(std::move(spec));
  }
  return specs;
}

}  // namespace endoscan::sim
