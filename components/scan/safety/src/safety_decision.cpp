#include "endoscan/scan/safety_decision.hpp"

#include <string>

namespace endoscan::scan {

const char* to_string(SafetyAction action) {
  switch (action) {
    case SafetyAction::kPass: return "pass";
    case SafetyAction::kClamp: return "clamp";
    case SafetyAction::kHold: return "hold";
    case SafetyAction::kStop: return "stop";
  }
  return "unknown";
}

const char* to_string(SafetyReason reason) {
  // Indexed by the enum's value; the static_assert keeps the two in step.
  static const char* const kNames[] = {
      "none",           "step_translation",  "step_rotation",     "workspace",
      "penetration",    "no_feasible_step",  "stale_pose",        "tracking_lost",
      "stale_measured_cp", "stale_command",  "robot_not_enabled", "robot_not_homed",
      "robot_busy",     "robot_fault",       "external_stop",     "invalid_command"};
  static_assert(sizeof(kNames) / sizeof(kNames[0]) == kSafetyReasonCount);
  const auto i = static_cast<std::size_t>(reason);
  return i < kSafetyReasonCount ? kNames[i] : "unknown";
}

std::uint64_t SafetyStatus::count(SafetyAction action) const {
  const auto i = static_cast<std::size_t>(action);
  return i < kSafetyActionCount ? action_counts[i] : 0;
}

std::uint64_t SafetyStatus::count(SafetyReason reason) const {
  const auto i = static_cast<std::size_t>(reason);
  return i < kSafetyReasonCount ? reason_counts[i] : 0;
}

std::string SafetyStatus::summary() const {
  std::string s = stopped ? std::string("STOPPED (") + to_string(stop_reason) + "): " + stop_message
                          : std::string("ok");
  s += " | last: " + std::string(to_string(last_action));
  if (last_reason != SafetyReason::kNone) s += std::string(" (") + to_string(last_reason) + ")";
  s += " | checks " + std::to_string(checks);
  for (std::size_t i = 0; i < kSafetyActionCount; ++i) {
    s += std::string(", ") + to_string(static_cast<SafetyAction>(i)) + " " +
         std::to_string(action_counts[i]);
  }
  for (std::size_t i = 1; i < kSafetyReasonCount; ++i) {
    if (reason_counts[i] == 0) continue;
    s += std::string(", ") + to_string(static_cast<SafetyReason>(i)) + " " +
         std::to_string(reason_counts[i]);
  }
  return s;
}

}  // namespace endoscan::scan
