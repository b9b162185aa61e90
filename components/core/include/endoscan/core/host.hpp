#pragma once
/// @file host.hpp
/// Runs one or more components in this process (composition).

#include "endoscan/core/component.hpp"
#include "endoscan/core/context.hpp"
#include "endoscan/core/status.hpp"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::core {

/// One component instance to run: which type, under which node name, with which parameters.
struct ComponentSpec {
  std::string component;
  std::string node_name;                 ///< defaults to the component name
  std::vector<std::string> param_files;  ///< ROS 2 parameter YAML
  std::vector<std::pair<std::string, std::string>> overrides;  ///< key, YAML value
  std::string overrides_source = "command line";
  std::map<std::string, std::string> remappings;
};

/// Builds components on one shared Context and tears them down in reverse order: every
/// executor stops before any component is destroyed, so no callback runs on a dying object.
/// add() validates parameters fully (types, ranges, unknown keys) before the component
/// runs; its error is the one line a user needs.
class ComponentHost {
 public:
  ComponentHost(const ComponentRegistry& registry, std::unique_ptr<Context> context);
  ~ComponentHost();
  ComponentHost(const ComponentHost&) = delete;
  ComponentHost& operator=(const ComponentHost&) = delete;

  Status add(const ComponentSpec& spec);
  void start_all();
  void stop_all();
  /// The declared parameters of the component added last (for `--list-params`).
  const Params* last_params() const;

 private:
  struct Instance {
    std::unique_ptr<Node> node;
    std::unique_ptr<Component> component;
  };
  const ComponentRegistry& registry_;
  std::unique_ptr<Context> context_;
  std::vector<Instance> instances_;
};

/// Blocks SIGINT and SIGTERM in this thread and every thread created after it, so that
/// wait_for_shutdown_signal() can take them synchronously. Call first thing in main().
void block_shutdown_signals();
/// Waits for SIGINT or SIGTERM (or the timeout, if positive); returns the signal, 0 on timeout.
int wait_for_shutdown_signal(double timeout_s = 0.0);

/// For commands that never wait for a signal themselves (evaluations, scans, calibrations),
/// where the blocked SIGINT and SIGTERM would otherwise do nothing: a thread takes the first
/// one, runs the shutdown hooks (newest first: stop the child processes this one started) and
/// ends the process with 128 + the signal. A second signal during the hooks ends it at once.
void exit_on_shutdown_signal();
/// Work a shutdown by signal does before the process ends; returns a handle for removal. A
/// hook must not add or remove hooks.
int add_shutdown_hook(std::function<void()> hook);
/// Waits for the hook if it is running (so that what it uses may then be destroyed).
void remove_shutdown_hook(int handle);

}  // namespace endoscan::core
