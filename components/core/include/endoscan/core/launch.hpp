#pragma once
/// @file launch.hpp
/// Launch files: which components run, composed in which processes, and their supervision.

#include "endoscan/core/component.hpp"
#include "endoscan/core/host.hpp"
#include "endoscan/core/status.hpp"

#include <map>
#include <string>
#include <vector>

namespace endoscan::core {

/// One OS process of a launch: the components composed in it and how to supervise it.
struct LaunchProcess {
  std::string name;
  std::vector<ComponentSpec> components;
  std::map<std::string, std::string> environment;  ///< added to the launch's environment
  bool respawn = false;         ///< restart after it dies, instead of stopping the launch
  double respawn_delay_s = 1.0;
};

/// A parsed, validated launch file (see bringup/ and the README for the format). Paths in
/// it are relative to the file's own folder.
struct LaunchFile {
  std::string path;
  std::map<std::string, std::string> environment;
  std::vector<LaunchProcess> processes;
};

/// Parses and checks `path`: unknown keys, unknown components, missing parameter files and
/// duplicate node names are errors naming the file and the key.
Status load_launch_file(const std::string& path, const ComponentRegistry& registry,
                        LaunchFile* out);

/// Supervisor: starts one child process per LaunchProcess (re-executing `self_exe` with
/// `launch <file> --process <name>`), forwards SIGINT/SIGTERM, logs each child's death with
/// its exit status, respawns or shuts down as the file says, and kills children that have
/// not exited `grace_s` after the shutdown request. Returns the exit code for the launch:
/// 0 after a requested shutdown, else the first failing child's status.
int supervise_launch(const LaunchFile& launch, const std::string& self_exe, double grace_s = 1.5);

/// Child side: composes the components of one process and runs them until SIGINT/SIGTERM.
int run_launch_process(const LaunchFile& launch, const std::string& process_name,
                       const ComponentRegistry& registry);

/// Runs `specs` in this process until a shutdown signal; the shared body of `endoscan run`
/// and of each launched process. Returns 0, or 2 after printing the start-up error.
int run_components(const std::vector<ComponentSpec>& specs, const ComponentRegistry& registry,
                   const std::string& participant_name);

}  // namespace endoscan::core
