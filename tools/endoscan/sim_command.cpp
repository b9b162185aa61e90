#include "commands.hpp"

#include "registry.hpp"
#include "snapshot.hpp"

#include "endoscan/core/launch.hpp"
#include "endoscan/core/logging.hpp"

#include <cstdio>
#include <memory>

namespace endoscan::cli {
namespace {

struct SimOptions {
  std::string scenario;
  std::vector<std::string> overrides;
};

int run_sim(const SimOptions& options) {
  core::ComponentSpec spec;
  spec.component = "sim";
  spec.param_files = {options.scenario};
  for (const auto& text : options.overrides) {
    const auto pos = text.find(":=");
    if (pos == std::string::npos) {
      std::fprintf(stderr, "error: -p '%s' is not of the form key:=value\n", text.c_str());
      return 2;
    }
    spec.overrides.emplace_back(text.substr(0, pos), text.substr(pos + 2));
  }
  return core::run_components({spec}, component_registry(), "sim");
}

int snapshot(const sim::SnapshotOptions& options) {
  try {
    const core::Status status = sim::write_snapshot(options);
    if (!status) {
      std::fprintf(stderr, "error: %s\n", status.message().c_str());
      return 2;
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 2;
  }
  std::printf("wrote %s/{left,right,pcle}.png, depth.tiff, surface.ply, truth.yaml\n", options.out_dir.c_str());
  return 0;
}

}  // namespace

void add_sim_command(CLI::App& app, Action* action) {
  auto options = std::make_shared<SimOptions>();
  CLI::App* cmd = app.add_subcommand("sim", "Run the simulated twin (one process, one world)");
  cmd->add_option("--scenario", options->scenario, "Scenario file, e.g. config/sim/kidney_phantom.yaml")
      ->check(CLI::ExistingFile);
  cmd->add_option("-p,--param", options->overrides, "Override a scenario parameter: key:=value");
  cmd->callback([cmd, options, action] {
    if (cmd->get_subcommands().empty()) *action = [options] { return run_sim(*options); };
  });

  auto shot = std::make_shared<sim::SnapshotOptions>();
  CLI::App* snap = cmd->add_subcommand("snapshot", "Write what every device sees at one probe pose");
  snap->add_option("--scenario", shot->scenario_file, "Scenario file")->required()->check(CLI::ExistingFile);
  snap->add_option("--out", shot->out_dir, "Output folder")->required();
  snap->add_option("--tip-x-mm", shot->tip_x_mm, "Tissue-frame x of the point under the probe");
  snap->add_option("--tip-y-mm", shot->tip_y_mm, "Tissue-frame y of the point under the probe");
  snap->add_option("--standoff-um", shot->standoff_um, "Tip above the surface (negative: pressed in)");
  snap->callback([shot, action] { *action = [shot] { return snapshot(*shot); }; });
}

}  // namespace endoscan::cli
