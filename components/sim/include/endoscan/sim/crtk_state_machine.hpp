#pragma once
/// @file crtk_state_machine.hpp
/// The CRTK operating state of a dVRK arm (crtk_msgs/OperatingState: state, is_homed, is_busy).

#include <string>

namespace endoscan::sim {

enum class CrtkState { kDisabled, kEnabled, kPaused, kFault };

/// The wire spelling of a state: "DISABLED", "ENABLED", "PAUSED", "FAULT".
const char* to_string(CrtkState state);

struct CrtkStateMachineConfig {
  /// Homing keeps the arm busy at least this long (sim time), and until the arm is at home.
  double homing_duration_s = 1.5;
};

/// Outcome of a state_command.
struct CrtkCommandResult {
  bool accepted = false;  ///< valid in the current state (it may still change nothing)
  bool changed = false;   ///< state, is_homed or is_busy changed: publish operating_state
  std::string reason;     ///< why the command was ignored; empty when accepted
};

/// The dVRK's CRTK state machine. States DISABLED, ENABLED, PAUSED, FAULT plus is_homed and
/// is_busy. state_command strings: `enable` (DISABLED -> ENABLED), `disable` (any -> DISABLED),
/// `home` (DISABLED or ENABLED -> ENABLED, busy and not homed until homing completes),
/// `unhome` (clears is_homed; from FAULT it also goes to DISABLED), `pause` (ENABLED ->
/// PAUSED), `resume` (PAUSED -> ENABLED). FAULT accepts only `disable` and `unhome`; anything
/// not valid in the current state is ignored and the reason reported, never half-applied.
/// Motion commands are accepted only when `ready()`: ENABLED and homed. `disable` keeps
/// is_homed (the dVRK's potentiometers keep the homing across power cycles); `unhome` clears
/// it. Every mutator returns whether (state, is_homed, is_busy) changed, and `take_changed()`
/// latches the same for a component that publishes operating_state on change.
class CrtkStateMachine {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  explicit CrtkStateMachine(const CrtkStateMachineConfig& config = {});

  CrtkCommandResult command(const std::string& state_command);
  /// Advances homing by dt_s (>= 0); homing completes once its time is up and `at_home`.
  bool step(double dt_s, bool at_home);
  /// Enters FAULT with a reason (kept until FAULT is left); returns the change flag.
  bool fault(const std::string& reason);
  /// Busy with a motion (move_cp); only while ready(), else ignored. Returns the change flag.
  bool set_motion_busy(bool busy);

  CrtkState state() const { return state_; }
  bool is_homed() const { return homed_; }
  bool is_busy() const { return homing_ || motion_busy_; }
  bool is_homing() const { return homing_; }
  bool ready() const { return state_ == CrtkState::kEnabled && homed_; }
  bool is_powered() const { return state_ == CrtkState::kEnabled || state_ == CrtkState::kPaused; }
  const std::string& fault_reason() const { return fault_reason_; }
  /// "ENABLED, homed, busy" etc., for messages.
  std::string describe() const;
  /// True once after any change since the last call.
  bool take_changed();

 private:
  struct Snapshot {
    CrtkState state;
    bool homed;
    bool busy;
  };
  Snapshot snapshot() const { return {state_, homed_, is_busy()}; }
  bool commit(const Snapshot& before);
  CrtkCommandResult ignore(const std::string& command, const char* why) const;
  CrtkCommandResult enter(CrtkState state, bool homed, bool homing);
  CrtkCommandResult command_in_fault(const std::string& command);

  CrtkStateMachineConfig config_;
  CrtkState state_ = CrtkState::kDisabled;
  bool homed_ = false;
  bool homing_ = false;
  bool motion_busy_ = false;
  double homing_elapsed_s_ = 0.0;
  bool changed_ = false;
  std::string fault_reason_;
};

}  // namespace endoscan::sim
