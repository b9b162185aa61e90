#include "endoscan/core/host.hpp"

#include "endoscan/core/logging.hpp"

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace endoscan::core {

ComponentHost::ComponentHost(const ComponentRegistry& registry, std::unique_ptr<Context> context)
    : registry_(registry), context_(std::move(context)) {}

ComponentHost::~ComponentHost() { stop_all(); }

Status ComponentHost::add(const ComponentSpec& spec) {
  const ComponentInfo* info = registry_.find(spec.component);
  if (info == nullptr) {
    return Status::error("unknown component '" + spec.component +
                         "' (see `endoscan components`)");
  }
  const std::string node_name = spec.node_name.empty() ? spec.component : spec.node_name;
  try {
    Params params = ParameterFiles::load(spec.param_files).for_node(node_name);
    for (const auto& [key, value] : spec.overrides) params.set(key, value, spec.overrides_source);
    Instance instance;
    instance.node = std::make_unique<Node>(*context_, node_name, std::move(params),
                                           spec.remappings);
    instance.component = info->factory(*instance.node, instance.node->params());
    instance.node->params().check_all_declared();
    instances_.push_back(std::move(instance));
  } catch (const ParameterError& error) {
    return Status::error(error.what());
  } catch (const std::exception& error) {
    return Status::error(node_name + ": " + error.what());
  }
  return Status::ok();
}

void ComponentHost::start_all() {
  for (auto& instance : instances_) instance.node->start();
}

void ComponentHost::stop_all() {
  for (auto& instance : instances_) instance.node->stop();
  while (!instances_.empty()) {
    instances_.back().component.reset();
    instances_.pop_back();
  }
}

const Params* ComponentHost::last_params() const {
  return instances_.empty() ? nullptr : &instances_.back().node->params();
}

namespace {

sigset_t shutdown_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  return signals;
}

}  // namespace

void block_shutdown_signals() {
  const sigset_t signals = shutdown_signals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
}

int wait_for_shutdown_signal(double timeout_s) {
  const sigset_t signals = shutdown_signals();
  if (timeout_s <= 0.0) {
    int signal_number = 0;
    sigwait(&signals, &signal_number);
    return signal_number;
  }
  // sigtimedwait also returns (EINTR) when another signal's handler ran: wait out the rest,
  // so that a caller never takes an interruption for its timeout.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (auto left = deadline - std::chrono::steady_clock::now(); left.count() > 0;
       left = deadline - std::chrono::steady_clock::now()) {
    const auto left_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    timespec timeout{};
    timeout.tv_sec = static_cast<time_t>(left_ns / 1'000'000'000);
    timeout.tv_nsec = static_cast<long>(left_ns % 1'000'000'000);
    const int taken = sigtimedwait(&signals, nullptr, &timeout);
    if (taken > 0) return taken;
    if (errno != EINTR) return 0;
  }
  return 0;
}

namespace {

struct ShutdownHooks {
  std::mutex mutex;
  std::map<int, std::function<void()>> hooks;  ///< by handle, oldest first
  int next_handle = 1;
};

ShutdownHooks& shutdown_hooks() {
  static ShutdownHooks instance;
  return instance;
}

void run_hooks_and_exit(int signal_number) {
  std::fprintf(stderr, "\n%s: stopping what this command started (again to force)\n",
               signal_number == SIGINT ? "interrupted" : "terminated");
  // A second signal now takes its default action: this thread no longer blocks it.
  const sigset_t signals = shutdown_signals();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
  ShutdownHooks& registry = shutdown_hooks();
  std::lock_guard<std::mutex> lock(registry.mutex);
  for (auto it = registry.hooks.rbegin(); it != registry.hooks.rend(); ++it) it->second();
  std::fflush(nullptr);
  _exit(128 + signal_number);
}

}  // namespace

void exit_on_shutdown_signal() {
  std::thread([] { run_hooks_and_exit(wait_for_shutdown_signal()); }).detach();
}

int add_shutdown_hook(std::function<void()> hook) {
  ShutdownHooks& registry = shutdown_hooks();
  std::lock_guard<std::mutex> lock(registry.mutex);
  const int handle = registry.next_handle++;
  registry.hooks.emplace(handle, std::move(hook));
  return handle;
}

void remove_shutdown_hook(int handle) {
  ShutdownHooks& registry = shutdown_hooks();
  std::lock_guard<std::mutex> lock(registry.mutex);
  registry.hooks.erase(handle);
}

}  // namespace endoscan::core
