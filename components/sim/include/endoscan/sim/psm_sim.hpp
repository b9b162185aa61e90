#pragma once
/// @file psm_sim.hpp
/// The simulated da Vinci PSM behind the dVRK's CRTK interface (/PSM1/...): servo_cp and
/// move_cp in; measured_cp, setpoint_cp, measured_js, operating_state out; and ground truth.

#include "endoscan/sim/crtk_state_machine.hpp"
#include "endoscan/sim/divot_constraint.hpp"
#include "endoscan/sim/psm_error_model.hpp"
#include "endoscan/sim/psm_kinematics.hpp"

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::sim {

/// Everything about the simulated arm. Thresholds mirror the dVRK's safety checks.
struct PsmSimConfig {
  PsmKinematicsConfig kinematics;  ///< nominal kinematics (what measured_cp and IK use)
  PsmErrorModelConfig error;       ///< how the true arm differs (seeded)
  CrtkStateMachineConfig crtk;
  double substep_s = 0.001;        ///< internal integration step: 1 kHz, the dVRK's servo rate
  PsmJoints initial_joints = (PsmJoints() << 0.0, 0.0, 0.05, 0.0, 0.0, 0.0).finished();
  PsmJoints home_joints = (PsmJoints() << 0.0, 0.0, 0.05, 0.0, 0.0, 0.0).finished();  ///< tip 54 mm below the RCM
  double max_servo_step_m = 0.005;        ///< servo_cp farther than this from setpoint_cp -> FAULT
  double max_servo_step_rad = 0.17453292519943295;  ///< 10 deg, same for rotation
  double quaternion_norm_tolerance = 1e-3;          ///< | |q| - 1 | beyond this -> FAULT
  /// A goal this far outside a joint limit faults; closer, it is clipped to the limit.
  PsmJoints joint_limit_fault_margin = (PsmJoints() << 0.05, 0.05, 0.005, 0.05, 0.05, 0.05).finished();
  /// |setpoint - motor| beyond this on any joint -> FAULT (the dVRK's tracking-error check).
  PsmJoints tracking_error_limit = (PsmJoints() << 0.15, 0.15, 0.015, 0.3, 0.3, 0.3).finished();
  /// Average joint speed of move_cp and homing trajectories (peak is 1.875x, below rate_limit).
  PsmJoints move_velocity = (PsmJoints() << 0.6, 0.6, 0.05, 1.5, 1.5, 1.5).finished();
  double min_move_duration_s = 0.1;  ///< so even a null move_cp shows is_busy true then false
  std::size_t max_events = 100;      ///< oldest events are dropped beyond this
  /// Divot (hand-guided pivot): how fast the tip is pushed back into it, per s (with the servo's
  /// 30 ms lag the loop is critically damped at ~8/s; 10 settles in ~0.3 s, slightly overshooting).
  double divot_gain_per_s = 10.0;
  double divot_seated_m = 5e-7;       ///< a move_cp ends once the true tip is this close to the divot
  double divot_seat_timeout_s = 2.0;  ///< ... or this long after its trajectory, with a warning
};

enum class PsmCommandStatus {
  kApplied,   ///< accepted and applied
  kIgnored,   ///< not valid now (arm not ENABLED and homed, unknown command): nothing changed
  kRejected,  ///< invalid (NaN, non-unit quaternion, jump, joint limit): never applied, arm in FAULT
};

struct PsmCommandResult {
  PsmCommandStatus status = PsmCommandStatus::kIgnored;
  std::string reason;  ///< empty when applied
  bool applied() const { return status == PsmCommandStatus::kApplied; }
};

/// sensor_msgs/JointState without the header: dVRK joint names, positions and velocities.
struct PsmJointState {
  std::vector<std::string> name;
  PsmJoints position = PsmJoints::Zero();
  PsmJoints velocity = PsmJoints::Zero();
};

/// What the dVRK reports on its error / warning / status topics.
struct PsmEvent {
  enum class Level { kStatus, kWarning, kError };
  Level level = Level::kStatus;
  std::string message;
};

/// The simulated PSM: nominal kinematics + error model (the plant) + CRTK state machine, on a
/// fixed-step clock. `step(dt_s)` may be called at any rate (e.g. 100 Hz with the published
/// topics); it integrates internally at `substep_s` (1 kHz). servo_cp is a direct setpoint
/// (IK of the pose, clipped to the joint limits); move_cp plans a joint-space quintic to the
/// IK goal (as the dVRK plans move_cp in joint space), is_busy true until it ends; homing
/// moves to `home_joints`. Commands are ignored unless ENABLED and homed. A setpoint with
/// NaN/inf, a quaternion whose norm is off by more than the tolerance, a servo_cp jump beyond
/// the step limits, an unreachable pose or a goal far outside the joint limits is rejected with
/// a reason and sends the arm to FAULT, never applied; so does a tracking error beyond
/// `tracking_error_limit` during a step. Unpowered (DISABLED, FAULT) the arm holds still.
/// Outputs: measured_cp = FK_nominal(measured joints), setpoint_cp = FK_nominal(setpoint
/// joints), measured_js, the operating state, and the ground truth true_cp = FK_true(actual
/// joints) for /sim/truth only.
///
/// Divot (the physical pivot calibration: the tip rests in a divot, a person turns the tool):
/// `engage_divot` seats the TRUE tip where it is; until `release_divot` (or "home", or leaving
/// ENABLED), servo_cp and move_cp goals are orientations only: the arm realises each rotation
/// with the position that keeps the true tip in the divot (DivotConstraint, closed on the true
/// kinematics), and a move_cp stays busy until the tip is seated. measured_cp is unchanged, the
/// nominal FK of the measured joints, so it shows the arm's kinematic errors as a pivot would.
class PsmSim {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  explicit PsmSim(const PsmSimConfig& config = {});

  PsmCommandResult state_command(const std::string& command);
  /// The raw geometry_msgs/Pose: position (m) and quaternion (x, y, z, w), checked as received.
  PsmCommandResult servo_cp(const Vec3& position_m, const Eigen::Vector4d& quaternion_xyzw);
  PsmCommandResult servo_cp(const Pose& T_base_ee);
  PsmCommandResult move_cp(const Vec3& position_m, const Eigen::Vector4d& quaternion_xyzw);
  PsmCommandResult move_cp(const Pose& T_base_ee);

  /// Seats the true tip, at `tip_in_ee_m` in the true end-effector frame, in a divot where it is
  /// now. Only when ENABLED and homed; a tip farther than 0.1 m from E is rejected (ignored).
  PsmCommandResult engage_divot(const Vec3& tip_in_ee_m);
  /// Lifts the tip out of the divot: goals are full poses again. No-op when not engaged.
  void release_divot();
  bool divot_engaged() const { return divot_.has_value(); }
  /// The true tip's distance from the divot (m); 0 when not engaged.
  double divot_tip_error_m() const;

  /// Advances simulation time by dt_s, in (0, 1] s; throws std::invalid_argument otherwise.
  void step(double dt_s);

  const Pose& measured_cp() const { return measured_cp_; }
  const Pose& setpoint_cp() const { return setpoint_cp_; }
  const Pose& true_cp() const { return true_cp_; }  ///< ground truth T_base_ee
  PsmJointState measured_js() const;
  PsmJointState setpoint_js() const;
  PsmJointState true_js() const;  ///< ground truth joints (after backlash and deflection)

  const CrtkStateMachine& crtk() const { return crtk_; }
  CrtkState operating_state() const { return crtk_.state(); }
  bool is_homed() const { return crtk_.is_homed(); }
  bool is_busy() const { return crtk_.is_busy(); }
  /// True once after any change of (state, is_homed, is_busy): publish operating_state.
  bool take_operating_state_changed() { return crtk_.take_changed(); }
  std::vector<PsmEvent> take_events();

  double time_s() const { return time_s_; }
  const PsmKinematics& kinematics() const { return kinematics_; }
  const PsmErrorModel& error_model() const { return plant_; }
  const PsmSimConfig& config() const { return config_; }

 private:
  struct JointMove {
    PsmJoints start;
    PsmJoints goal;
    double duration_s = 0.0;
    double elapsed_s = 0.0;
  };
  enum class MotionKind { kServo, kMove };

  PsmCommandResult command_pose(MotionKind kind, const Vec3& position_m, const Eigen::Vector4d& q_xyzw);
  std::optional<PsmCommandResult> check_ready(const char* what);
  std::string parse_pose(const Vec3& position_m, const Eigen::Vector4d& q_xyzw, Pose& pose) const;
  std::string check_jump(const Pose& goal) const;
  std::string solve_goal(const Pose& goal, PsmJoints& q) const;
  PsmCommandResult reject(const char* what, const std::string& why);
  void plan_move(const PsmJoints& goal);
  void substep(double dt_s);
  void advance_move(double dt_s);
  void hold_tip_in_divot(double dt_s);
  bool divot_seated(double dt_s);
  void check_tracking();
  void refresh_outputs();
  void push_event(PsmEvent::Level level, const std::string& message);
  PsmJointState joint_state(const PsmJoints& position, const PsmJoints& velocity) const;

  PsmSimConfig config_;
  PsmKinematics kinematics_;
  PsmErrorModel plant_;
  CrtkStateMachine crtk_;
  PsmJoints setpoint_;
  std::optional<JointMove> move_;
  std::optional<DivotConstraint> divot_;
  Eigen::Matrix3d divot_rotation_ = Eigen::Matrix3d::Identity();  ///< the nominal rotation goal in the divot
  double divot_seat_wait_s_ = 0.0;  ///< since the move's trajectory ended, waiting for the tip to seat
  double time_s_ = 0.0;
  Pose measured_cp_ = Pose::Identity();
  Pose setpoint_cp_ = Pose::Identity();
  Pose true_cp_ = Pose::Identity();
  std::deque<PsmEvent> events_;
};

/// Result of following a trajectory on kinematics alone (the paper's mode KM): errors of the
/// TRUE end-effector pose against the planned pose, one per waypoint.
struct KinematicsOnlyTrial {
  bool ok = false;
  std::string error;  ///< why the trial stopped early (the arm faulted, bad input)
  std::vector<double> translation_error_mm;
  std::vector<double> rotation_error_deg;
  double translation_mean_mm = 0.0;
  double translation_std_mm = 0.0;
  double rotation_mean_deg = 0.0;
  double rotation_std_deg = 0.0;
};

/// Enables and homes a fresh arm (error seed = `seed`), move_cp's it to `T_base_start`, then
/// follows `trajectory_in_base` at `speed_m_s` (rotation at most 0.35 rad/s) by sending
/// servo_cp at 100 Hz with the planned poses themselves, as a kinematics-only controller does.
/// Each waypoint's error is taken in the tick whose command is that waypoint (so servo lag is
/// included). Throws std::invalid_argument on an empty trajectory, a non-finite pose or speed.
KinematicsOnlyTrial run_kinematics_only_trial(const PsmSimConfig& config, const Pose& T_base_start,
                                              const std::vector<Pose>& trajectory_in_base, double speed_m_s,
                                              std::uint32_t seed);

/// One scan like the paper's: a standby pose, a global approach (lerp + slerp over ~30 mm and
/// ~20 deg to a pose normal to the tissue) and a local Archimedean spiral or raster 2 mm wide.
struct KinematicsOnlyTrialSpec {
  std::string name;
  Pose T_base_start = Pose::Identity();
  std::vector<Pose> trajectory_in_base;
  double speed_m_s = 0.002;
  std::uint32_t seed = 1;
};

/// The default scenario's trials (deterministic): region i has its tip 60-80 mm below the RCM,
/// up to 12 mm off the RCM axis, a surface normal tilted up to 30 deg; even i a spiral, odd i a
/// raster; seed i + 1.
std::vector<KinematicsOnlyTrialSpec> default_kinematics_only_trials(std::size_t count = 10);

}  // namespace endoscan::sim
