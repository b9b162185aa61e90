// endoscan: the single command-line entry point (components, launch, topic tools).
#include "bag_commands.hpp"
#include "commands.hpp"

#include "endoscan/core/host.hpp"
#include "endoscan/core/logging.hpp"

#include <unistd.h>

#include <climits>
#include <cstdlib>

namespace {

std::string self_executable(const char* argv0) {
  char path[PATH_MAX] = {};
  const ssize_t length = readlink("/proc/self/exe", path, sizeof(path) - 1);
  return length > 0 ? std::string(path, static_cast<std::size_t>(length)) : std::string(argv0);
}

}  // namespace

int main(int argc, char** argv) {
  // Before any thread exists, so every thread inherits the mask and shutdown is synchronous.
  endoscan::core::block_shutdown_signals();
  CLI::App app{"endoscan: autonomous robotic endomicroscopy (ROS 2 compatible, on Fast DDS)"};
  app.require_subcommand(1);
  std::string log_level;
  std::string transport;
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->envname("ENDOSCAN_LOG_LEVEL");
  app.add_option("--transport", transport,
                 "shm+udp (default), udp or shm; same as ENDOSCAN_TRANSPORT");
  endoscan::cli::Action action;
  endoscan::cli::add_run_command(app, &action);
  endoscan::cli::add_launch_command(app, &action, self_executable(argv[0]));
  endoscan::cli::add_components_command(app, &action);
  endoscan::cli::add_topic_command(app, &action);
  endoscan::cli::add_sim_command(app, &action);
  endoscan::cli::add_calibrate_command(app, &action);
  endoscan::cli::add_stereo_command(app, &action);
  endoscan::cli::add_evaluate_command(app, &action);
  endoscan::cli::add_mosaic_command(app, &action);
  endoscan::cli::add_fuse_command(app, &action);
  endoscan::cli::add_scan_command(app, &action);
  endoscan::cli::add_record_command(app, &action);
  endoscan::cli::add_play_command(app, &action);
  endoscan::cli::add_bag_command(app, &action);
  CLI11_PARSE(app, argc, argv);
  if (!log_level.empty() && !endoscan::core::set_log_level(log_level)) {
    std::fprintf(stderr, "error: --log-level: unknown level '%s'\n", log_level.c_str());
    return 2;
  }
  if (!transport.empty()) setenv("ENDOSCAN_TRANSPORT", transport.c_str(), 1);
  // These never wait for a signal themselves (launch, run, sim and topic do): without the
  // watcher, Ctrl-C would do nothing while they run.
  for (const char* name : {"evaluate", "calibrate", "stereo", "mosaic", "scan"}) {
    if (app.got_subcommand(name)) endoscan::core::exit_on_shutdown_signal();
  }
  return action ? action() : 0;
}
