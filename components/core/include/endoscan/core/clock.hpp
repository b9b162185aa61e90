#pragma once
/// @file clock.hpp
/// ROS time: the system clock, or the simulation's clock received on /clock.

#include <atomic>
#include <cstdint>

namespace endoscan::core {

/// Time in nanoseconds since the epoch, as ROS stamps messages. In system mode it is the
/// wall clock; in simulation mode (`use_sim_time: true`) it is the last value received on
/// /clock (rosgraph_msgs/Clock), so a simulator or a recording played back can run faster
/// or slower than real time. Before the first /clock message simulation time is 0, and
/// timers driven by it do not fire, as in ROS 2.
class Clock {
 public:
  enum class Source { kSystem, kSimulation };

  explicit Clock(Source source = Source::kSystem) : source_(source) {}

  std::int64_t now_ns() const;
  Source source() const { return source_; }
  bool is_simulation() const { return source_ == Source::kSimulation; }
  /// Called with each /clock sample; ignored in system mode.
  void set_simulation_time_ns(std::int64_t time_ns) { sim_time_ns_.store(time_ns); }

 private:
  Source source_;
  std::atomic<std::int64_t> sim_time_ns_{0};
};

/// Monotonic nanoseconds for durations and latency on one machine (never stamped on the wire).
std::int64_t steady_ns();

}  // namespace endoscan::core
