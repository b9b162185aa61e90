#include "endoscan/core/launch.hpp"

#include "endoscan/core/logging.hpp"

#include <yaml-cpp/yaml.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <thread>

namespace endoscan::core {
namespace {

namespace fs = std::filesystem;

class LaunchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void check_keys(const YAML::Node& node, const std::set<std::string>& allowed,
                const std::string& file, const std::string& where) {
  if (!node.IsMap()) throw LaunchError(file + ": " + where + ": expected a map");
  for (const auto& item : node) {
    const std::string key = item.first.as<std::string>();
    if (allowed.count(key) == 0) {
      throw LaunchError(file + ": " + where + (where.empty() ? "" : ".") + key +
                        ": unknown key");
    }
  }
}

std::map<std::string, std::string> string_map(const YAML::Node& node, const std::string& file,
                                              const std::string& where) {
  std::map<std::string, std::string> values;
  if (!node) return values;
  if (!node.IsMap()) throw LaunchError(file + ": " + where + ": expected a map");
  for (const auto& item : node) {
    values[item.first.as<std::string>()] = item.second.as<std::string>();
  }
  return values;
}

std::vector<std::string> param_files(const YAML::Node& node, const fs::path& base,
                                     const std::string& file, const std::string& where) {
  std::vector<std::string> paths;
  if (!node) return paths;
  const YAML::Node list = node.IsSequence() ? node : YAML::Node(std::vector<YAML::Node>{node});
  for (const auto& entry : list) {
    const fs::path path = base / entry.as<std::string>();
    if (!fs::exists(path)) {
      throw LaunchError(file + ": " + where + ": no such parameter file " + path.string());
    }
    paths.push_back(path.lexically_normal().string());
  }
  return paths;
}

ComponentSpec parse_component(const YAML::Node& node, const fs::path& base,
                              const ComponentRegistry& registry, const std::string& file,
                              const std::string& where) {
  check_keys(node, {"component", "name", "params", "parameters", "remap"}, file, where);
  ComponentSpec spec;
  if (!node["component"]) throw LaunchError(file + ": " + where + ".component: missing");
  spec.component = node["component"].as<std::string>();
  if (registry.find(spec.component) == nullptr) {
    throw LaunchError(file + ": " + where + ".component: unknown component '" + spec.component +
                      "'");
  }
  spec.node_name = node["name"] ? node["name"].as<std::string>() : spec.component;
  spec.param_files = param_files(node["params"], base, file, where + ".params");
  for (const auto& [key, value] : string_map(node["parameters"], file, where + ".parameters")) {
    spec.overrides.emplace_back(key, value);
  }
  spec.overrides_source = file + " (" + where + ".parameters)";
  spec.remappings = string_map(node["remap"], file, where + ".remap");
  return spec;
}

LaunchProcess parse_process(const YAML::Node& node, const fs::path& base,
                            const ComponentRegistry& registry, const std::string& file,
                            const std::string& where) {
  check_keys(node, {"name", "components", "environment", "respawn", "respawn_delay_s"}, file,
             where);
  LaunchProcess process;
  if (!node["name"]) throw LaunchError(file + ": " + where + ".name: missing");
  process.name = node["name"].as<std::string>();
  process.environment = string_map(node["environment"], file, where + ".environment");
  process.respawn = node["respawn"] && node["respawn"].as<bool>();
  if (node["respawn_delay_s"]) process.respawn_delay_s = node["respawn_delay_s"].as<double>();
  const YAML::Node components = node["components"];
  if (!components || !components.IsSequence() || components.size() == 0) {
    throw LaunchError(file + ": " + where + ".components: expected a non-empty list");
  }
  for (std::size_t i = 0; i < components.size(); ++i) {
    process.components.push_back(parse_component(
        components[i], base, registry, file, where + ".components[" + std::to_string(i) + "]"));
  }
  return process;
}

void check_unique_names(const LaunchFile& launch) {
  std::map<std::string, std::string> processes;  // name -> where first seen
  std::map<std::string, std::string> nodes;
  for (std::size_t p = 0; p < launch.processes.size(); ++p) {
    const LaunchProcess& process = launch.processes[p];
    const std::string where = "processes[" + std::to_string(p) + "]";
    if (const auto [it, added] = processes.emplace(process.name, where); !added) {
      throw LaunchError(launch.path + ": " + where + ".name: duplicate process name '" +
                        process.name + "' (also " + it->second + ")");
    }
    for (std::size_t c = 0; c < process.components.size(); ++c) {
      const ComponentSpec& spec = process.components[c];
      const std::string at = where + ".components[" + std::to_string(c) + "]";
      if (const auto [it, added] = nodes.emplace(spec.node_name, at); !added) {
        throw LaunchError(launch.path + ": " + at + ".name: duplicate node name '" +
                          spec.node_name + "' (also " + it->second + ")");
      }
    }
  }
}

}  // namespace

Status load_launch_file(const std::string& path, const ComponentRegistry& registry,
                        LaunchFile* out) {
  try {
    const YAML::Node root = YAML::LoadFile(path);
    check_keys(root, {"environment", "processes"}, path, "");
    LaunchFile launch;
    launch.path = path;
    launch.environment = string_map(root["environment"], path, "environment");
    const YAML::Node processes = root["processes"];
    if (!processes || !processes.IsSequence() || processes.size() == 0) {
      throw LaunchError(path + ": processes: expected a non-empty list");
    }
    const fs::path base = fs::path(path).parent_path();
    for (std::size_t i = 0; i < processes.size(); ++i) {
      launch.processes.push_back(parse_process(processes[i], base, registry, path,
                                               "processes[" + std::to_string(i) + "]"));
    }
    check_unique_names(launch);
    *out = std::move(launch);
  } catch (const YAML::BadFile&) {
    return Status::error(path + ": cannot read the launch file");
  } catch (const YAML::Exception& error) {
    return Status::error(path + ":" + std::to_string(error.mark.line + 1) + ": " + error.msg);
  } catch (const LaunchError& error) {
    return Status::error(error.what());
  }
  return Status::ok();
}

int run_components(const std::vector<ComponentSpec>& specs, const ComponentRegistry& registry,
                   const std::string& participant_name) {
  auto log = logger("launch");
  ContextOptions options;
  options.participant_name = participant_name;
  std::unique_ptr<Context> context;
  Status status = ContextOptions::from_environment(&options);
  if (status) status = Context::create(options, &context);
  if (!status) {
    log->error("{}", status.message());
    return 2;
  }
  ComponentHost host(registry, std::move(context));
  for (const auto& spec : specs) {
    if (Status added = host.add(spec); !added) {
      log->error("{}", added.message());
      return 2;
    }
  }
  host.start_all();
  const int signal_number = wait_for_shutdown_signal();
  log->debug("{}: signal {}, shutting down", participant_name, signal_number);
  host.stop_all();
  return 0;
}

int run_launch_process(const LaunchFile& launch, const std::string& process_name,
                       const ComponentRegistry& registry) {
  for (const auto& process : launch.processes) {
    if (process.name == process_name) {
      return run_components(process.components, registry, process.name);
    }
  }
  logger("launch")->error("{}: no process named '{}'", launch.path, process_name);
  return 2;
}

}  // namespace endoscan::core
