#pragma once
/// @file launched_system.hpp
/// An `endoscan launch <file>` started by an evaluation: its own ROS domain, loopback only,
/// a temporary working directory (where the mosaicker's relative save_dir lands).

#include "endoscan/core/status.hpp"

#include <sys/types.h>

#include <string>

namespace endoscan::cli {

/// Runs this executable's `launch` subcommand as a child process on a random free-looking
/// ROS_DOMAIN_ID with ROS_LOCALHOST_ONLY=1, in `work_dir`, its output in work_dir/launch.log.
/// The same domain is set in this process's environment so that sessions opened afterwards
/// (ScanSession) talk to it. Only this child's PID is ever signalled: stop() sends SIGINT
/// (the launch stops its processes and the mosaicker saves the open region), then SIGKILL
/// after the grace period. The destructor stops it if still running, and so does a SIGINT or
/// SIGTERM to this process once core::exit_on_shutdown_signal() is on.
class LaunchedSystem {
 public:
  LaunchedSystem() = default;
  ~LaunchedSystem();
  LaunchedSystem(const LaunchedSystem&) = delete;
  LaunchedSystem& operator=(const LaunchedSystem&) = delete;

  /// Starts `launch_file` (absolute, or relative to work_dir) in work_dir (created).
  core::Status start(const std::string& launch_file, const std::string& work_dir);
  /// SIGINT, then SIGKILL after grace_s; the exit code, 128+signal, or -1 if never started.
  int stop(double grace_s = 20.0);
  bool running();
  int domain_id() const { return domain_id_; }
  pid_t pid() const { return pid_; }  ///< -1 when not running
  const std::string& log_path() const { return log_path_; }

 private:
  pid_t pid_ = -1;
  int shutdown_hook_ = 0;  ///< stops the child if this process is interrupted (0: none)
  int exit_code_ = -1;
  int domain_id_ = 0;
  std::string log_path_;
};

}  // namespace endoscan::cli
