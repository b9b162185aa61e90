#include "launched_system.hpp"

#include "endoscan/core/host.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

namespace endoscan::cli {
namespace {

constexpr double kSignalGraceS = 20.0;  // the launch saves the open region's mosaic first

int decode(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return -1;
}

std::string self_executable() {
  std::array<char, 4096> buffer{};
  const ssize_t n = readlink("/proc/self/exe", buffer.data(), buffer.size() - 1);
  return n > 0 ? std::string(buffer.data(), static_cast<std::size_t>(n)) : std::string("endoscan");
}

// Runs in the forked child only: output to the log, the domain in the environment, exec.
[[noreturn]] void exec_launch(const std::string& exe, const std::string& launch_file, const std::string& work_dir,
                              const std::string& log_path) {
  const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
  }
  if (chdir(work_dir.c_str()) != 0) _exit(126);
  setpgid(0, 0);  // its own group, so that a hung launch's processes can be killed with it
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  std::vector<std::string> argv = {exe, "launch", launch_file};
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (std::string& arg : argv) args.push_back(arg.data());
  args.push_back(nullptr);
  execv(args[0], args.data());
  std::perror("execv");
  _exit(127);
}

constexpr int kStillRunning = -2;

// Waits up to timeout_s for the child to exit: its exit code (as decode() gives it), -1 when it
// is no longer ours to wait for (reaped by another thread), or kStillRunning.
int reap_within(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int wait_status = 0;
    const pid_t reaped = waitpid(pid, &wait_status, WNOHANG);
    if (reaped == pid) return decode(wait_status);
    if (reaped < 0) return -1;
    if (std::chrono::steady_clock::now() > deadline) return kStillRunning;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// SIGINT, then SIGKILL to the group it leads (see exec_launch) after grace_s. Used by stop()
// and, with the pid as started, on the signal thread when this process is interrupted.
int interrupt_then_kill(pid_t pid, double grace_s) {
  kill(pid, SIGINT);
  const int code = reap_within(pid, grace_s);
  if (code != kStillRunning) return code;
  std::fprintf(stderr, "warning: the launch (pid %d) did not stop in %.0f s; killing it\n", static_cast<int>(pid), grace_s);
  kill(-pid, SIGKILL);
  return reap_within(pid, grace_s);
}

}  // namespace

LaunchedSystem::~LaunchedSystem() { stop(5.0); }

core::Status LaunchedSystem::start(const std::string& launch_file, const std::string& work_dir) {
  if (pid_ > 0) return core::Status::error("the launch is already running");
  std::error_code ec;
  std::filesystem::create_directories(work_dir, ec);
  if (ec) return core::Status::error("cannot create " + work_dir + ": " + ec.message());
  std::random_device device;
  // Above the range the tests draw from (1-232), so a running test suite is not joined.
  domain_id_ = std::uniform_int_distribution<int>(150, 230)(device);
  setenv("ROS_DOMAIN_ID", std::to_string(domain_id_).c_str(), 1);
  setenv("ROS_LOCALHOST_ONLY", "1", 1);
  log_path_ = (std::filesystem::path(work_dir) / "launch.log").string();
  const std::string exe = self_executable();
  pid_ = fork();
  if (pid_ == 0) exec_launch(exe, launch_file, work_dir, log_path_);
  if (pid_ < 0) return core::Status::error("fork failed");
  const pid_t child = pid_;
  shutdown_hook_ = core::add_shutdown_hook([child] { interrupt_then_kill(child, kSignalGraceS); });
  return core::Status::ok();
}

bool LaunchedSystem::running() {
  if (pid_ <= 0) return false;
  int wait_status = 0;
  if (waitpid(pid_, &wait_status, WNOHANG) != pid_) return true;
  exit_code_ = decode(wait_status);
  pid_ = -1;
  return false;
}

int LaunchedSystem::stop(double grace_s) {
  if (shutdown_hook_ != 0) core::remove_shutdown_hook(shutdown_hook_);
  shutdown_hook_ = 0;
  if (!running()) return exit_code_;
  const int code = interrupt_then_kill(pid_, grace_s);
  if (code == kStillRunning) return exit_code_;
  exit_code_ = code;
  pid_ = -1;
  return exit_code_;
}

}  // namespace endoscan::cli
