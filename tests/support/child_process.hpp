#pragma once
/// @file child_process.hpp
/// Test support: start a program as a separate process, read its output, stop it by PID.

#include <sys/types.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace endoscan::test {

/// A child process started with extra environment variables and its stdout/stderr sent to
/// a temporary file. The destructor ends it (SIGTERM, then SIGKILL) if it still runs, so a
/// failing test never leaks processes. Only this PID is ever signalled.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv,
               const std::map<std::string, std::string>& environment = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Waits up to `timeout_s`; returns the exit code, 128+signal if killed, -1 on timeout.
  int wait(double timeout_s);
  /// Sends `signal_number` if still running.
  void signal(int signal_number);
  /// SIGTERM, then SIGKILL after `grace_s`; returns the exit code as wait() does.
  int stop(double grace_s = 2.0);
  bool running();
  /// Everything the process wrote so far (stdout and stderr, interleaved).
  std::string output() const;
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int exit_code_ = -1;
  std::string output_path_;
};

/// A ROS domain id in [1, 232] unlikely to collide with parallel tests.
int random_domain_id();

/// Polls `condition` every 2 ms until it holds or `timeout_s` passes.
template <class Condition>
bool wait_until(Condition condition, double timeout_s = 5.0);

template <class Condition, class Rep, class Period>
bool wait_until(Condition condition, std::chrono::duration<Rep, Period> timeout) {
  return wait_until(condition, std::chrono::duration<double>(timeout).count());
}

}  // namespace endoscan::test

#include <chrono>
#include <thread>

template <class Condition>
bool endoscan::test::wait_until(Condition condition, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return condition();
}
