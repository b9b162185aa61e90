// The launch supervisor: one child process per launch-file process.
#include "endoscan/core/launch.hpp"

#include "endoscan/core/clock.hpp"
#include "endoscan/core/logging.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <vector>

namespace endoscan::core {
namespace {

constexpr double kPollS = 0.05;
constexpr std::int64_t kNsPerSecond = 1'000'000'000LL;

struct Child {
  const LaunchProcess* process = nullptr;
  pid_t pid = -1;
  std::int64_t restart_at_ns = -1;  ///< steady time of a pending respawn, -1 if none
};

[[noreturn]] void exec_child(const LaunchFile& launch, const LaunchProcess& process,
                             const std::string& self_exe) {
  for (const auto& [key, value] : launch.environment) setenv(key.c_str(), value.c_str(), 1);
  for (const auto& [key, value] : process.environment) setenv(key.c_str(), value.c_str(), 1);
  sigset_t none;
  sigemptyset(&none);
  pthread_sigmask(SIG_SETMASK, &none, nullptr);
  std::vector<std::string> args = {self_exe, "launch", launch.path, "--process", process.name};
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  execv(self_exe.c_str(), argv.data());
  std::fprintf(stderr, "cannot start %s: %s\n", self_exe.c_str(), std::strerror(errno));
  _exit(127);
}

void spawn(const LaunchFile& launch, const std::string& self_exe, Child* child) {
  const pid_t pid = fork();
  if (pid == 0) exec_child(launch, *child->process, self_exe);
  child->pid = pid;
  child->restart_at_ns = -1;
  logger("launch")->info("started process '{}' (pid {})", child->process->name, pid);
}

std::string describe_exit(int wait_status) {
  if (WIFEXITED(wait_status)) return "exited with status " + std::to_string(WEXITSTATUS(wait_status));
  if (WIFSIGNALED(wait_status)) {
    const int signal_number = WTERMSIG(wait_status);
    return "was killed by signal " + std::to_string(signal_number) + " (" +
           strsignal(signal_number) + ")";
  }
  return "ended";
}

int exit_code_of(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  return 128 + (WIFSIGNALED(wait_status) ? WTERMSIG(wait_status) : 0);
}

Child* find_child(std::vector<Child>& children, pid_t pid) {
  for (auto& child : children) {
    if (child.pid == pid) return &child;
  }
  return nullptr;
}

// Reaps dead children; returns true when the launch must shut down (exit code in *code).
bool reap(std::vector<Child>& children, int* code) {
  int wait_status = 0;
  for (pid_t pid; (pid = waitpid(-1, &wait_status, WNOHANG)) > 0;) {
    Child* child = find_child(children, pid);
    if (child == nullptr) continue;
    child->pid = -1;
    const LaunchProcess& process = *child->process;
    logger("launch")->warn("process '{}' (pid {}) {}", process.name, pid,
                           describe_exit(wait_status));
    if (process.respawn) {
      child->restart_at_ns = steady_ns() + static_cast<std::int64_t>(process.respawn_delay_s *
                                                                     kNsPerSecond);
      logger("launch")->info("respawning '{}' in {} s", process.name, process.respawn_delay_s);
      continue;
    }
    *code = exit_code_of(wait_status);
    return true;
  }
  return false;
}

void stop_children(std::vector<Child>& children, double grace_s) {
  for (const auto& child : children) {
    if (child.pid > 0) kill(child.pid, SIGTERM);
  }
  const std::int64_t deadline = steady_ns() + static_cast<std::int64_t>(grace_s * kNsPerSecond);
  for (auto& child : children) {
    while (child.pid > 0) {
      int wait_status = 0;
      if (waitpid(child.pid, &wait_status, WNOHANG) == child.pid) {
        child.pid = -1;
      } else if (steady_ns() > deadline) {
        logger("launch")->warn("process '{}' did not stop in {} s: killing it",
                               child.process->name, grace_s);
        kill(child.pid, SIGKILL);
        waitpid(child.pid, &wait_status, 0);
        child.pid = -1;
      } else {
        usleep(10'000);
      }
    }
  }
}

}  // namespace

int supervise_launch(const LaunchFile& launch, const std::string& self_exe, double grace_s) {
  std::vector<Child> children;
  children.reserve(launch.processes.size());
  for (const auto& process : launch.processes) children.push_back(Child{&process, -1, -1});
  for (auto& child : children) spawn(launch, self_exe, &child);
  int code = 0;
  for (;;) {
    if (const int signal_number = wait_for_shutdown_signal(kPollS); signal_number != 0) {
      logger("launch")->info("{}: stopping every process", strsignal(signal_number));
      break;
    }
    if (reap(children, &code)) break;
    for (auto& child : children) {
      if (child.restart_at_ns >= 0 && steady_ns() >= child.restart_at_ns) {
        spawn(launch, self_exe, &child);
      }
    }
  }
  stop_children(children, grace_s);
  return code;
}

}  // namespace endoscan::core
