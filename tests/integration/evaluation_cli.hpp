#pragma once
/// @file evaluation_cli.hpp
/// Runs an `endoscan evaluate ...` command line that writes its results as JSON, for the
/// evaluation CLI tests.

#include "child_process.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace endoscan::test {

/// Runs `argv` with `--json <a file of this process>` appended, waiting up to timeout_s;
/// returns the exit code, the parsed JSON in `json` when it exited 0, its output in `output`.
inline int run_with_json(std::vector<std::string> argv, const std::string& name, double timeout_s,
                         nlohmann::json* json, std::string* output) {
  const std::string json_path = "/tmp/endoscan_" + name + "_" + std::to_string(getpid()) + ".json";
  std::filesystem::remove(json_path);
  argv.insert(argv.end(), {"--json", json_path});
  ChildProcess run(argv);
  const int code = run.wait(timeout_s);
  *output = run.output();
  if (code == 0 && std::filesystem::exists(json_path)) {
    std::ifstream in(json_path);
    *json = nlohmann::json::parse(in);
  }
  std::filesystem::remove(json_path);
  return code;
}

}  // namespace endoscan::test
