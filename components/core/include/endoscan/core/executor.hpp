#pragma once
/// @file executor.hpp
/// One thread per component that runs its callbacks and timers in order.

#include "endoscan/core/clock.hpp"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace endoscan::core {

class Executor;

/// A periodic callback on an executor. Destroying or cancelling it stops further calls;
/// a call already running finishes.
class Timer {
 public:
  void cancel() { cancelled_.store(true); }
  bool cancelled() const { return cancelled_.load(); }

 private:
  friend class Executor;
  Timer(std::int64_t period_ns, std::function<void()> callback)
      : period_ns_(period_ns), callback_(std::move(callback)) {}
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;
  std::function<void()> callback_;
  std::atomic<bool> cancelled_{false};
};

/// Runs a component's subscription callbacks and timers on its own thread, one at a time,
/// so component code needs no locks of its own and never runs on a Fast DDS listener
/// thread (where blocking would stall the middleware). Jobs posted before start() wait;
/// jobs posted after stop() are dropped. Timers follow the node's clock, so under
/// simulation time they speed up and slow down with it.
class Executor {
 public:
  Executor(std::string name, const Clock& clock);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  void start();
  /// Stops the thread after the job in progress and waits for it (from inside one of its own
  /// jobs it cannot wait: the next stop() from another thread does); safe to call twice.
  void stop();
  void post(std::function<void()> job);
  std::shared_ptr<Timer> add_timer(std::int64_t period_ns, std::function<void()> callback);
  /// True when called from this executor's own thread.
  bool in_executor_thread() const { return std::this_thread::get_id() == thread_.get_id(); }

 private:
  void run();
  bool run_due_timers();
  std::int64_t wait_budget_ns() const;

  std::string name_;
  const Clock& clock_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::weak_ptr<Timer>> timers_;
  bool running_ = false;
  bool stopped_ = false;
  std::mutex join_mutex_;  ///< one joiner at a time when several threads call stop()
  std::thread thread_;
};

}  // namespace endoscan::core
