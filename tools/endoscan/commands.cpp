#include "commands.hpp"

#include "registry.hpp"
#include "topic_tools.hpp"

#include "endoscan/core/host.hpp"
#include "endoscan/core/launch.hpp"
#include "endoscan/core/logging.hpp"

#include <cstdio>
#include <cstdlib>
#include <memory>

namespace endoscan::cli {
namespace {

struct RunOptions {
  std::string component;
  std::string node_name;
  std::vector<std::string> param_files;
  std::vector<std::string> overrides;  ///< "key:=value"
  std::vector<std::string> remaps;     ///< "from:=to"
  bool list_params = false;
};

core::Status split_assignment(const std::string& text, std::string* key, std::string* value) {
  const auto pos = text.find(":=");
  if (pos == std::string::npos || pos == 0) {
    return core::Status::error("'" + text + "' is not of the form key:=value");
  }
  *key = text.substr(0, pos);
  *value = text.substr(pos + 2);
  return core::Status::ok();
}

core::Status to_spec(const RunOptions& options, core::ComponentSpec* spec) {
  spec->component = options.component;
  spec->node_name = options.node_name;
  spec->param_files = options.param_files;
  for (const auto& text : options.overrides) {
    std::string key, value;
    if (core::Status status = split_assignment(text, &key, &value); !status) return status;
    spec->overrides.emplace_back(key, value);
  }
  for (const auto& text : options.remaps) {
    std::string from, to;
    if (core::Status status = split_assignment(text, &from, &to); !status) return status;
    spec->remappings[from] = to;
  }
  return core::Status::ok();
}

void print_params(const core::Params& params) {
  for (const auto& p : params.declarations()) {
    if (p.key.rfind("qos_overrides.", 0) == 0) continue;
    std::printf("%s (%s) = %s  [default %s%s%s]\n    %s\n", p.key.c_str(), p.type.c_str(),
                p.value.c_str(), p.default_value.c_str(), p.constraint.empty() ? "" : ", ",
                p.constraint.c_str(), p.description.c_str());
  }
}

// Builds the component without starting it and prints its declared parameters.
int list_params(const core::ComponentSpec& spec) {
  core::ContextOptions options;
  std::unique_ptr<core::Context> context;
  core::Status status = core::ContextOptions::from_environment(&options);
  if (status) status = core::Context::create(options, &context);
  if (!status) return std::fprintf(stderr, "error: %s\n", status.message().c_str()), 2;
  core::ComponentHost host(component_registry(), std::move(context));
  if (status = host.add(spec); !status) {
    return std::fprintf(stderr, "error: %s\n", status.message().c_str()), 2;
  }
  print_params(*host.last_params());
  return 0;
}

int run(const RunOptions& options) {
  core::ComponentSpec spec;
  if (core::Status status = to_spec(options, &spec); !status) {
    return std::fprintf(stderr, "error: %s\n", status.message().c_str()), 2;
  }
  if (options.list_params) return list_params(spec);
  const std::string name = spec.node_name.empty() ? spec.component : spec.node_name;
  return core::run_components({spec}, component_registry(), name);
}

int launch(const std::string& path, const std::string& process, const std::string& self_exe) {
  core::LaunchFile launch_file;
  if (core::Status status = core::load_launch_file(path, component_registry(), &launch_file);
      !status) {
    core::logger("launch")->error("{}", status.message());
    return 2;
  }
  if (!process.empty()) return core::run_launch_process(launch_file, process, component_registry());
  return core::supervise_launch(launch_file, self_exe);
}

}  // namespace

void add_run_command(CLI::App& app, Action* action) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", "Run one component in this process");
  cmd->add_option("component", options->component, "Component name (see `endoscan components`)")
      ->required();
  cmd->add_option("--params", options->param_files, "ROS 2 parameter YAML file(s)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--name", options->node_name, "Node name (default: the component name)");
  cmd->add_option("-p,--param", options->overrides, "Override a parameter: key:=value");
  cmd->add_option("-r,--remap", options->remaps, "Remap a topic: /from:=/to");
  cmd->add_flag("--list-params", options->list_params,
                "Print the declared parameters (description, default, range) and exit");
  cmd->callback([options, action] { *action = [options] { return run(*options); }; });
}

void add_launch_command(CLI::App& app, Action* action, const std::string& self_exe) {
  auto path = std::make_shared<std::string>();
  auto process = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("launch", "Run the components a launch file lists");
  cmd->add_option("file", *path, "Launch file, e.g. bringup/demo.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--process", *process, "Run only this process of the file (used by the "
                                         "launcher for its children)")
      ->group("");
  cmd->callback([path, process, action, self_exe] {
    *action = [path, process, self_exe] { return launch(*path, *process, self_exe); };
  });
}

void add_components_command(CLI::App& app, Action* action) {
  CLI::App* cmd = app.add_subcommand("components", "List the components this build can run");
  cmd->callback([action] {
    *action = [] {
      for (const auto* info : component_registry().list()) {
        std::printf("%-24s %s\n", info->name.c_str(), info->description.c_str());
      }
      return 0;
    };
  });
}

void add_topic_command(CLI::App& app, Action* action) {
  CLI::App* topic = app.add_subcommand("topic", "Inspect topics, like `ros2 topic`");
  topic->require_subcommand(1);

  auto list = std::make_shared<TopicListOptions>();
  CLI::App* list_cmd = topic->add_subcommand("list", "Topics seen by discovery");
  list_cmd->add_flag("-t,--show-types", list->show_types, "Also print each topic's type");
  list_cmd->add_flag("--include-non-ros", list->include_non_ros, "Also list non-ROS DDS topics");
  list_cmd->add_option("--wait-s", list->wait_s, "Seconds to listen to discovery");
  list_cmd->callback([list, action] { *action = [list] { return topic_list(*list); }; });

  auto echo = std::make_shared<TopicEchoOptions>();
  CLI::App* echo_cmd = topic->add_subcommand("echo", "Print the messages of a topic as YAML");
  echo_cmd->add_option("topic", echo->topic, "Topic name, e.g. /PSM1/measured_cp")->required();
  echo_cmd->add_option("type", echo->type, "Message type (default: from discovery)");
  echo_cmd->add_flag("--full", echo->full, "Print arrays in full");
  echo_cmd->add_option("-n,--count", echo->count, "Stop after this many messages");
  echo_cmd->add_option("--wait-s", echo->wait_s, "Seconds to wait for a publisher");
  echo_cmd->callback([echo, action] { *action = [echo] { return topic_echo(*echo); }; });

  auto hz = std::make_shared<TopicHzOptions>();
  CLI::App* hz_cmd = topic->add_subcommand("hz", "Print the rate of a topic every second");
  hz_cmd->add_option("topic", hz->topic, "Topic name")->required();
  hz_cmd->add_option("-w,--window", hz->window, "Messages the statistics cover");
  hz_cmd->add_option("--duration-s", hz->duration_s, "Stop after this many seconds");
  hz_cmd->add_option("--wait-s", hz->wait_s, "Seconds to wait for a publisher");
  hz_cmd->callback([hz, action] { *action = [hz] { return topic_hz(*hz); }; });
}

}  // namespace endoscan::cli
