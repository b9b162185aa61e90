#include "commands.hpp"

#include "registry.hpp"
#include "snapshot.hpp"

#include "endoscan/core/launch.hpp"
#include "endoscan/core/logging.hpp"
#include "endoscan/sim/calibration_board.hpp"

#include <cstdint>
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
  std::printf("wrote %s/{left,right,pcle}.png, depth.tiff, surface.ply, calibration.yaml, truth.yaml\n", options.out_dir.c_str());
  return 0;
}

/// `sim calibration-images`: the simulated laparoscope's view of a chessboard in N poses.
struct CalibrationImagesOptions {
  std::string out_dir;
  int views = 15;
  double square_mm = sim::ChessboardConfig{}.square_mm;
  std::string board = "9x6";
  std::uint32_t seed = sim::CalibrationPoseConfig{}.seed;
};

int calibration_images(const CalibrationImagesOptions& options) {
  sim::CalibrationSetOptions set;
  if (!parse_board(options.board, &set.board.inner_cols, &set.board.inner_rows)) {
    std::fprintf(stderr, "error: --board '%s': expected COLSxROWS, e.g. 9x6\n", options.board.c_str());
    return 2;
  }
  set.out_dir = options.out_dir;
  set.board.square_mm = options.square_mm;
  set.poses.views = options.views;
  set.poses.seed = options.seed;
  try {
    sim::write_calibration_set(set);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 2;
  }
  std::printf("wrote %s/left01..%02d.png, right01..%02d.png, truth.yaml\n", options.out_dir.c_str(),
              options.views, options.views);
  return 0;
}

void add_calibration_images_command(CLI::App* sim_cmd, Action* action) {
  auto options = std::make_shared<CalibrationImagesOptions>();
  CLI::App* cmd = sim_cmd->add_subcommand(
      "calibration-images", "Render chessboard pairs for `endoscan calibrate stereo`, with truth");
  cmd->add_option("--out", options->out_dir, "Output folder")->required();
  cmd->add_option("--views", options->views, "Number of board poses (1..99)")->capture_default_str();
  cmd->add_option("--square-mm", options->square_mm, "Square side in mm")->capture_default_str();
  cmd->add_option("--board", options->board, "Inner corners COLSxROWS")->capture_default_str();
  cmd->add_option("--seed", options->seed, "Poses and sensor noise")->capture_default_str();
  cmd->callback([options, action] { *action = [options] { return calibration_images(*options); }; });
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
  add_calibration_images_command(cmd, action);
}

}  // namespace endoscan::cli
