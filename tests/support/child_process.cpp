#include "child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace endoscan::test {
namespace {

int decode(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return -1;
}

std::string make_output_path() {
  char path[] = "/tmp/endoscan_child_XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) throw std::runtime_error("mkstemp failed");
  close(fd);
  return path;
}

[[noreturn]] void exec_child(const std::vector<std::string>& argv,
                             const std::map<std::string, std::string>& environment,
                             const std::string& output_path) {
  const int fd = open(output_path.c_str(), O_WRONLY | O_TRUNC);
  dup2(fd, STDOUT_FILENO);
  dup2(fd, STDERR_FILENO);
  for (const auto& [key, value] : environment) setenv(key.c_str(), value.c_str(), 1);
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  execv(args[0], args.data());
  std::perror("execv");
  _exit(127);
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv,
                           const std::map<std::string, std::string>& environment)
    : output_path_(make_output_path()) {
  pid_ = fork();
  if (pid_ == 0) exec_child(argv, environment, output_path_);
  if (pid_ < 0) throw std::runtime_error("fork failed");
}

ChildProcess::~ChildProcess() {
  stop(1.0);
  std::remove(output_path_.c_str());
}

bool ChildProcess::running() {
  if (pid_ <= 0) return false;
  int wait_status = 0;
  if (waitpid(pid_, &wait_status, WNOHANG) == pid_) {
    exit_code_ = decode(wait_status);
    pid_ = -1;
    return false;
  }
  return true;
}

int ChildProcess::wait(double timeout_s) {
  wait_until([this] { return !running(); }, timeout_s);
  return running() ? -1 : exit_code_;
}

void ChildProcess::signal(int signal_number) {
  if (running()) kill(pid_, signal_number);
}

int ChildProcess::stop(double grace_s) {
  if (!running()) return exit_code_;
  kill(pid_, SIGTERM);
  if (wait(grace_s) >= 0) return exit_code_;
  kill(pid_, SIGKILL);
  return wait(grace_s);
}

std::string ChildProcess::output() const {
  std::ifstream file(output_path_);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

int random_domain_id() {
  std::random_device device;
  return std::uniform_int_distribution<int>(1, 232)(device);
}

}  // namespace endoscan::test
