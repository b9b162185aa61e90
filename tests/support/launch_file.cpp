#include "launch_file.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>

namespace endoscan::test {
namespace {

void make_params_absolute(const std::string& directory, YAML::Node component) {
  YAML::Node params = component["params"];
  if (params && params.IsSequence()) {
    for (std::size_t i = 0; i < params.size(); ++i) params[i] = directory + params[i].as<std::string>();
  } else if (params) {
    component["params"] = directory + params.as<std::string>();
  }
}

}  // namespace

std::string write_launch_file(const std::string& source_path, const std::string& path,
                              const ParameterOverrides& overrides) {
  const std::string directory = std::filesystem::path(source_path).parent_path().string() + "/";
  YAML::Node launch = YAML::LoadFile(source_path);
  for (YAML::Node process : launch["processes"]) {
    for (YAML::Node component : process["components"]) {
      make_params_absolute(directory, component);
      const auto changes = overrides.find(component["component"].as<std::string>());
      if (changes == overrides.end()) continue;
      for (const auto& [key, value] : changes->second) component["parameters"][key] = value;
    }
  }
  std::ofstream(path) << launch;
  return path;
}

}  // namespace endoscan::test
