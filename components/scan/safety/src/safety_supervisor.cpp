#include "endoscan/scan/safety_supervisor.hpp"

#include "safety_checks.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace endoscan::scan {

using core::Status;
using safety_detail::ms;

namespace {

SafetyDecision held(SafetyReason reason, std::string message) {
  SafetyDecision d;
  d.action = SafetyAction::kHold;
  d.reason = reason;
  d.message = std::move(message);
  return d;
}

std::int64_t timeout_ns(double timeout_ms) {
  return std::llround(timeout_ms * safety_detail::kMsToNs);
}

/// A hold if the input was never given, or its stamp is further than the timeout from now
/// in either direction (a stamp far in the future means a clock jump, not a fresh input).
std::optional<SafetyDecision> stale(const std::optional<std::int64_t>& stamp_ns,
                                    double timeout_ms, std::int64_t now_ns, SafetyReason reason,
                                    const std::string& name) {
  if (!stamp_ns) return held(reason, name + " never received");
  const std::int64_t age = now_ns - *stamp_ns;
  const std::int64_t limit = timeout_ns(timeout_ms);
  if (age > limit) {
    return held(reason, name + " is stale: " + ms(age) + " old (timeout " + ms(limit) + ")");
  }
  if (age < -limit) {
    return held(reason, name + " is " + ms(-age) + " in the future (clock jump?)");
  }
  return std::nullopt;
}

void keep_newest(std::optional<std::int64_t>* slot, std::int64_t stamp_ns) {
  if (!*slot || stamp_ns > **slot) *slot = stamp_ns;
}

}  // namespace

SafetySupervisor::SafetySupervisor() { (void)limiter_.configure(options_); }

Status SafetySupervisor::configure(const SafetyOptions& options) {
  if (Status s = limiter_.configure(options); !s) return s;
  options_ = options;
  last_sent_.reset();
  return Status::ok();
}

Status SafetySupervisor::set_region(const SafetyRegion& region) {
  return limiter_.set_region(region);
}

void SafetySupervisor::clear_region() { limiter_.clear_region(); }

void SafetySupervisor::feed_pose(std::int64_t stamp_ns) { keep_newest(&pose_stamp_ns_, stamp_ns); }

void SafetySupervisor::feed_tracking(bool ok, std::int64_t stamp_ns) {
  if (tracking_report_ns_ && stamp_ns < *tracking_report_ns_) return;  // out of order
  tracking_report_ns_ = stamp_ns;
  tracking_ok_ = ok;
  if (ok) keep_newest(&tracking_ok_ns_, stamp_ns);
}

Status SafetySupervisor::feed_measured_cp(const Eigen::Isometry3d& T_base_ee,
                                          std::int64_t stamp_ns) {
  if (std::string p = safety_detail::rigid_pose_problem(T_base_ee); !p.empty()) {
    ++counters_.rejected_inputs;
    return Status::error("safety: measured_cp " + p + "; not taken");
  }
  if (measured_stamp_ns_ && stamp_ns < *measured_stamp_ns_) return Status::ok();
  measured_stamp_ns_ = stamp_ns;
  measured_pose_ = T_base_ee;
  return Status::ok();
}

void SafetySupervisor::feed_robot_state(const std::string& operating_state, bool is_homed,
                                        bool is_busy) {
  robot_ = RobotState{true, operating_state, is_homed, is_busy};
  if (operating_state == "FAULT") latch(SafetyReason::kRobotFault, "PSM operating_state FAULT");
}

void SafetySupervisor::stop(const std::string& reason, const std::string& source) {
  auto it = std::find_if(stop_sources_.begin(), stop_sources_.end(),
                         [&](const auto& s) { return s.first == source; });
  if (it == stop_sources_.end()) {
    stop_sources_.emplace_back(source, reason);
  } else {
    it->second = reason;
  }
  latch(SafetyReason::kExternalStop, "/safety/stop from " + source + ": " + reason);
}

bool SafetySupervisor::release(const std::string& source) {
  const auto before = stop_sources_.size();
  stop_sources_.erase(std::remove_if(stop_sources_.begin(), stop_sources_.end(),
                                     [&](const auto& s) { return s.first == source; }),
                      stop_sources_.end());
  return stop_sources_.size() != before;
}

Status SafetySupervisor::reset() {
  if (!stop_sources_.empty()) {
    std::string holders;
    for (const auto& [source, reason] : stop_sources_) {
      holders += (holders.empty() ? "" : ", ") + source + " (" + reason + ")";
    }
    return Status::error("safety: reset refused: /safety/stop still held by " + holders);
  }
  if (robot_.known && robot_.state == "FAULT") {
    return Status::error(
        "safety: reset refused: the PSM is still in FAULT (disable it, then enable and home)");
  }
  latched_ = false;
  latch_reason_ = SafetyReason::kNone;
  latch_message_.clear();
  last_sent_.reset();
  return Status::ok();
}

void SafetySupervisor::latch(SafetyReason reason, const std::string& message) {
  last_sent_.reset();
  if (latched_) return;  // the first cause is the one to report
  latched_ = true;
  latch_reason_ = reason;
  latch_message_ = message;
  ++counters_.stops_latched;
}

SafetyDecision SafetySupervisor::check(const ServoCommand& command, std::int64_t now_ns) {
  SafetyDecision decision = decide(command, now_ns);
  if (decision.sends()) {
    last_sent_ = decision.command->T_base_ee;
  } else {
    last_sent_.reset();  // after any pause, steps count from where the arm really is
  }
  record(decision);
  return decision;
}

SafetyDecision SafetySupervisor::decide(const ServoCommand& command, std::int64_t now_ns) {
  if (std::string p = safety_detail::rigid_pose_problem(command.T_base_ee);
      !p.empty() && !latched_) {
    latch(SafetyReason::kInvalidCommand, "servo_cp command " + p);
  }
  if (latched_) {
    SafetyDecision d;
    d.action = SafetyAction::kStop;
    d.reason = latch_reason_;
    d.message = "stopped until reset(): " + latch_message_;
    return d;
  }
  if (auto d = check_robot()) return *d;
  if (auto d = check_watchdog(now_ns)) return *d;
  if (auto d = stale(command.stamp_ns, options_.command_timeout_ms, now_ns,
                     SafetyReason::kStaleCommand, "the servo_cp command")) {
    return *d;
  }
  return limit(command);
}

std::optional<SafetyDecision> SafetySupervisor::check_robot() const {
  if (!robot_.known) {
    return held(SafetyReason::kRobotNotEnabled, "no PSM operating_state received yet");
  }
  if (robot_.state != "ENABLED") {
    const bool known = robot_.state == "DISABLED" || robot_.state == "PAUSED";
    return held(SafetyReason::kRobotNotEnabled,
                std::string(known ? "PSM operating_state " : "unknown PSM operating_state '") +
                    robot_.state + (known ? "" : "'") + "; motion needs ENABLED");
  }
  if (!robot_.homed) return held(SafetyReason::kRobotNotHomed, "PSM is not homed");
  if (robot_.busy) return held(SafetyReason::kRobotBusy, "PSM is busy (a move in progress)");
  return std::nullopt;
}

std::optional<SafetyDecision> SafetySupervisor::check_watchdog(std::int64_t now_ns) const {
  if (auto d = stale(measured_stamp_ns_, options_.measured_cp_timeout_ms, now_ns,
                     SafetyReason::kStaleMeasuredCp, "measured_cp")) {
    return d;
  }
  if (options_.watch_pose) {
    if (auto d = stale(pose_stamp_ns_, options_.pose_timeout_ms, now_ns,
                       SafetyReason::kStalePose, "/probe/pose")) {
      return d;
    }
  }
  if (options_.watch_tracking) return check_tracking(now_ns);
  return std::nullopt;
}

std::optional<SafetyDecision> SafetySupervisor::check_tracking(std::int64_t now_ns) const {
  auto d = stale(tracking_ok_ns_, options_.tracking_timeout_ms, now_ns,
                 SafetyReason::kTrackingLost, "tracking ok");
  if (!d || !tracking_ok_ns_) return d;
  // Say which: reports keep saying "lost", or no report arrives at all.
  const std::int64_t since_ok = now_ns - *tracking_ok_ns_;
  const std::string limit = " (timeout " + ms(timeout_ns(options_.tracking_timeout_ms)) + ")";
  if (!tracking_ok_) {
    d->message = "tracking lost for " + ms(since_ok) + limit;
  } else if (since_ok > 0) {
    d->message = "no tracking report for " + ms(since_ok) + limit;
  }
  return d;
}

SafetyDecision SafetySupervisor::limit(const ServoCommand& command) {
  const Eigen::Isometry3d& reference = last_sent_ ? *last_sent_ : measured_pose_;
  LimitedMotion m = limiter_.limit(reference, command.T_base_ee);
  SafetyDecision d;
  if (!m.feasible) {
    const bool box_hold = m.workspace && options_.outside_box == BoxPolicy::kHold;
    return held(box_hold ? SafetyReason::kWorkspace : SafetyReason::kNoFeasibleStep, m.detail);
  }
  if (m.penetration) d.limits.push_back(SafetyReason::kPenetration);
  if (m.workspace) d.limits.push_back(SafetyReason::kWorkspace);
  if (m.step_translation) d.limits.push_back(SafetyReason::kStepTranslation);
  if (m.step_rotation) d.limits.push_back(SafetyReason::kStepRotation);
  d.action = d.limits.empty() ? SafetyAction::kPass : SafetyAction::kClamp;
  d.reason = d.limits.empty() ? SafetyReason::kNone : d.limits.front();
  d.command = ServoCommand{command.stamp_ns, d.limits.empty() ? command.T_base_ee : m.pose};
  d.message = d.limits.empty() ? std::string() : "clamped: " + m.detail;
  return d;
}

void SafetySupervisor::record(const SafetyDecision& decision) {
  ++counters_.checks;
  ++counters_.action_counts[static_cast<std::size_t>(decision.action)];
  if (decision.action == SafetyAction::kClamp) {
    for (SafetyReason r : decision.limits) ++counters_.reason_counts[static_cast<std::size_t>(r)];
  } else if (decision.reason != SafetyReason::kNone) {
    ++counters_.reason_counts[static_cast<std::size_t>(decision.reason)];
  }
  counters_.last_action = decision.action;
  counters_.last_reason = decision.reason;
  counters_.last_message = decision.message;
}

SafetyStatus SafetySupervisor::status() const {
  SafetyStatus s = counters_;
  s.stopped = latched_;
  s.stop_reason = latch_reason_;
  s.stop_message = latch_message_;
  for (const auto& entry : stop_sources_) s.stop_sources.push_back(entry.first);
  return s;
}

}  // namespace endoscan::scan
