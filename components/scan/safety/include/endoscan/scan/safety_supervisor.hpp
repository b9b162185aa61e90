#pragma once
/// @file safety_supervisor.hpp
/// The safety supervisor between the visual servo and the PSM.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/motion_limiter.hpp"
#include "endoscan/scan/safety_decision.hpp"
#include "endoscan/scan/safety_options.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::scan {

/// Decides, for every candidate servo_cp command, whether it is sent as is, sent clamped,
/// held back or refused by a latched stop. In order: a latched stop (stop(), the PSM in
/// FAULT, a NaN or non-rigid command) refuses everything until reset(), which is itself
/// refused while a /safety/stop source still holds or the PSM is still in FAULT. Then holds,
/// which are not latched and end by themselves once their cause is gone: the PSM not
/// ENABLED, not homed or busy; measured_cp, /probe/pose or tracking (each optional in
/// kinematics-only mode) older than its timeout; the command itself stale. Then the
/// MotionLimiter's step, workspace and penetration limits, relative to the last command sent
/// or, after any hold or stop, to the measured pose. Time is only what the caller passes in
/// (`now_ns`, stamps): deterministic, no clocks, no threads, no exceptions, no logging (the
/// component logs status().summary()).
class SafetySupervisor {
 public:
  SafetySupervisor();

  /// Validates and takes the options; keeps the latch, inputs and region. On error nothing
  /// changes. The next command is limited relative to the measured pose.
  core::Status configure(const SafetyOptions& options);
  /// The region's box and surface for the tip; without one only the step limits apply.
  core::Status set_region(const SafetyRegion& region);
  void clear_region();

  /// Inputs of the watchdog; an older stamp than the newest one given is ignored.
  void feed_pose(std::int64_t stamp_ns);
  void feed_tracking(bool ok, std::int64_t stamp_ns);
  /// /PSM1/measured_cp; an error (counted, not taken) if NaN or not rigid.
  core::Status feed_measured_cp(const Eigen::Isometry3d& T_base_ee, std::int64_t stamp_ns);
  /// /PSM1/operating_state (CRTK: DISABLED, ENABLED, PAUSED, FAULT). FAULT latches a stop.
  void feed_robot_state(const std::string& operating_state, bool is_homed, bool is_busy);

  /// /safety/stop active: latches a stop at once; the source holds it until release().
  void stop(const std::string& reason, const std::string& source = "user");
  /// /safety/stop inactive from `source`; the latch stays until reset(). False if it held none.
  bool release(const std::string& source);
  /// Clears a latched stop, unless a source still holds one or the PSM is in FAULT.
  core::Status reset();

  /// The decision for one candidate command at time now_ns (counted).
  SafetyDecision check(const ServoCommand& command, std::int64_t now_ns);

  SafetyStatus status() const;
  const SafetyOptions& options() const { return options_; }

 private:
  struct RobotState {
    bool known = false;
    std::string state;
    bool homed = false;
    bool busy = false;
  };

  SafetyDecision decide(const ServoCommand& command, std::int64_t now_ns);
  std::optional<SafetyDecision> check_robot() const;
  std::optional<SafetyDecision> check_watchdog(std::int64_t now_ns) const;
  std::optional<SafetyDecision> check_tracking(std::int64_t now_ns) const;
  SafetyDecision limit(const ServoCommand& command);
  void latch(SafetyReason reason, const std::string& message);
  void record(const SafetyDecision& decision);

  SafetyOptions options_;
  MotionLimiter limiter_;
  RobotState robot_;
  std::optional<std::int64_t> pose_stamp_ns_;
  std::optional<std::int64_t> tracking_report_ns_;  ///< newest tracking report
  std::optional<std::int64_t> tracking_ok_ns_;      ///< newest report with ok == true
  bool tracking_ok_ = false;
  std::optional<std::int64_t> measured_stamp_ns_;
  Eigen::Isometry3d measured_pose_ = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Isometry3d> last_sent_;  ///< reset by any hold or stop
  bool latched_ = false;
  SafetyReason latch_reason_ = SafetyReason::kNone;
  std::string latch_message_;
  std::vector<std::pair<std::string, std::string>> stop_sources_;  ///< source, reason
  SafetyStatus counters_;  ///< counters and last decision; the latch fields filled by status()
};

}  // namespace endoscan::scan
