#pragma once
/// @file safety_decision.hpp
/// What the safety supervisor decided about one servo_cp command, why, and its counters.

#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::scan {

/// A candidate /PSM1/servo_cp: T_B^E (PSM1_base <- PSM1, metres) and its stamp.
struct ServoCommand {
  std::int64_t stamp_ns = 0;
  Eigen::Isometry3d T_base_ee = Eigen::Isometry3d::Identity();
};

/// What happens to a command.
enum class SafetyAction {
  kPass,   ///< sent unchanged
  kClamp,  ///< sent after being brought within the limits
  kHold,   ///< nothing sent; resumes by itself when the cause is gone
  kStop,   ///< nothing sent; latched until reset()
};
constexpr std::size_t kSafetyActionCount = 4;

/// Why; each a stable snake_case code (to_string) for /scan/status and the log.
enum class SafetyReason {
  kNone,             ///< passed
  kStepTranslation,  ///< clamp: translation step > max_step_mm
  kStepRotation,     ///< clamp: rotation step > max_step_deg
  kWorkspace,        ///< clamp (or hold, BoxPolicy::kHold): tip outside the box
  kPenetration,      ///< clamp: tip deeper than max_penetration_mm
  kNoFeasibleStep,   ///< hold: no pose on the way from the reference is within the limits
  kStalePose,        ///< hold: /probe/pose older than pose_timeout_ms
  kTrackingLost,     ///< hold: tracking not ok for tracking_timeout_ms
  kStaleMeasuredCp,  ///< hold: measured_cp older than measured_cp_timeout_ms
  kStaleCommand,     ///< hold: the command older than command_timeout_ms
  kRobotNotEnabled,  ///< hold: operating_state not ENABLED (or none received)
  kRobotNotHomed,    ///< hold: is_homed false
  kRobotBusy,        ///< hold: is_busy true (a move_cp or homing in progress)
  kRobotFault,       ///< stop: operating_state FAULT
  kExternalStop,     ///< stop: /safety/stop
  kInvalidCommand,   ///< stop: NaN, infinite or non-rigid command pose
};
constexpr std::size_t kSafetyReasonCount = 16;

const char* to_string(SafetyAction action);
const char* to_string(SafetyReason reason);

/// The outcome of SafetySupervisor::check().
struct SafetyDecision {
  SafetyAction action = SafetyAction::kHold;
  /// The first reason (for a clamp, the first of `limits`); kNone when passed.
  SafetyReason reason = SafetyReason::kNone;
  /// Every limit that acted on a clamped command (step, workspace, penetration).
  std::vector<SafetyReason> limits;
  /// The command to send: set for kPass and kClamp only. Keeps the candidate's stamp.
  std::optional<ServoCommand> command;
  std::string message;  ///< what happened, with the numbers; empty when passed

  bool sends() const { return command.has_value(); }
};

/// State and counters, for /scan/status and the log.
struct SafetyStatus {
  bool stopped = false;  ///< a stop is latched
  SafetyReason stop_reason = SafetyReason::kNone;
  std::string stop_message;
  std::vector<std::string> stop_sources;  ///< /safety/stop sources still holding a stop
  SafetyAction last_action = SafetyAction::kHold;
  SafetyReason last_reason = SafetyReason::kNone;
  std::string last_message;
  std::uint64_t checks = 0;
  std::array<std::uint64_t, kSafetyActionCount> action_counts{};
  /// Per reason: checks in which it acted (each limit of a clamp counted).
  std::array<std::uint64_t, kSafetyReasonCount> reason_counts{};
  std::uint64_t stops_latched = 0;    ///< latch events (stop(), FAULT, invalid command)
  std::uint64_t rejected_inputs = 0;  ///< feed_measured_cp() calls refused (NaN, non-rigid)

  std::uint64_t count(SafetyAction action) const;
  std::uint64_t count(SafetyReason reason) const;
  /// One line: "ok" or "STOPPED (<reason>): <message>", the last decision, non-zero counters.
  std::string summary() const;
};

}  // namespace endoscan::scan
