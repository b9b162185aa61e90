#include "endoscan/sim/crtk_state_machine.hpp"

#include <cmath>
#include <stdexcept>

namespace endoscan::sim {

const char* to_string(CrtkState state) {
  switch (state) {
    case CrtkState::kDisabled: return "DISABLED";
    case CrtkState::kEnabled: return "ENABLED";
    case CrtkState::kPaused: return "PAUSED";
    case CrtkState::kFault: return "FAULT";
  }
  return "UNKNOWN";
}

CrtkStateMachine::CrtkStateMachine(const CrtkStateMachineConfig& config) : config_(config) {
  if (!(config_.homing_duration_s >= 0.0 && config_.homing_duration_s <= 60.0)) {
    throw std::invalid_argument("CrtkStateMachineConfig.homing_duration_s: must be in [0, 60] s");
  }
}

std::string CrtkStateMachine::describe() const {
  std::string text = to_string(state_);
  text += homed_ ? ", homed" : ", not homed";
  if (homing_) text += ", homing";
  if (motion_busy_) text += ", busy";
  return text;
}

bool CrtkStateMachine::commit(const Snapshot& before) {
  const bool changed = before.state != state_ || before.homed != homed_ || before.busy != is_busy();
  changed_ = changed_ || changed;
  return changed;
}

bool CrtkStateMachine::take_changed() {
  const bool changed = changed_;
  changed_ = false;
  return changed;
}

CrtkCommandResult CrtkStateMachine::ignore(const std::string& command, const char* why) const {
  CrtkCommandResult result;
  result.reason = "state_command '" + command + "' ignored: " + why + " (arm is " + describe() + ")";
  return result;
}

CrtkCommandResult CrtkStateMachine::enter(CrtkState state, bool homed, bool homing) {
  const Snapshot before = snapshot();
  if (state_ == CrtkState::kFault && state != CrtkState::kFault) fault_reason_.clear();
  state_ = state;
  homed_ = homed;
  homing_ = homing;
  homing_elapsed_s_ = 0.0;
  motion_busy_ = false;
  CrtkCommandResult result;
  result.accepted = true;
  result.changed = commit(before);
  return result;
}

CrtkCommandResult CrtkStateMachine::command_in_fault(const std::string& command) {
  if (command == "disable") return enter(CrtkState::kDisabled, homed_, false);
  if (command == "unhome") return enter(CrtkState::kDisabled, false, false);
  return ignore(command, "FAULT accepts only disable or unhome");
}

CrtkCommandResult CrtkStateMachine::command(const std::string& c) {
  const bool known = c == "enable" || c == "disable" || c == "home" || c == "unhome" || c == "pause" ||
                     c == "resume";
  if (!known) return ignore(c, "unknown command (expected enable, disable, home, unhome, pause, resume)");
  if (state_ == CrtkState::kFault) return command_in_fault(c);
  const bool enabled = state_ == CrtkState::kEnabled;
  const bool paused = state_ == CrtkState::kPaused;
  if (c == "disable") return enter(CrtkState::kDisabled, homed_, false);
  if (c == "unhome") return enter(state_, false, false);
  if (c == "enable") {
    if (paused) return ignore(c, "the arm is paused, use resume");
    return enabled ? CrtkCommandResult{true, false, {}} : enter(CrtkState::kEnabled, homed_, false);
  }
  if (c == "home") {
    if (paused) return ignore(c, "the arm is paused, use resume first");
    return enter(CrtkState::kEnabled, false, true);
  }
  if (c == "pause") {
    if (!enabled && !paused) return ignore(c, "only an ENABLED arm can pause");
    return paused ? CrtkCommandResult{true, false, {}} : enter(CrtkState::kPaused, homed_, false);
  }
  if (!enabled && !paused) return ignore(c, "only a PAUSED arm can resume");  // "resume"
  return enabled ? CrtkCommandResult{true, false, {}} : enter(CrtkState::kEnabled, homed_, false);
}

bool CrtkStateMachine::step(double dt_s, bool at_home) {
  if (!(dt_s >= 0.0 && std::isfinite(dt_s))) throw std::invalid_argument("CrtkStateMachine::step: dt_s must be >= 0");
  if (!homing_) return false;
  homing_elapsed_s_ += dt_s;
  if (homing_elapsed_s_ < config_.homing_duration_s || !at_home) return false;
  const Snapshot before = snapshot();
  homing_ = false;
  homed_ = true;
  return commit(before);
}

bool CrtkStateMachine::fault(const std::string& reason) {
  if (state_ == CrtkState::kFault) return false;
  const Snapshot before = snapshot();
  state_ = CrtkState::kFault;
  homing_ = false;
  motion_busy_ = false;
  fault_reason_ = reason;
  return commit(before);
}

bool CrtkStateMachine::set_motion_busy(bool busy) {
  if (busy && !ready()) return false;
  const Snapshot before = snapshot();
  motion_busy_ = busy;
  return commit(before);
}

}  // namespace endoscan::sim
