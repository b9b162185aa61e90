// `endoscan evaluate`: accuracy against the simulator's ground truth.
#include "commands.hpp"
#include "stereo_evaluation.hpp"

#include <cstdio>
#include <fstream>
#include <memory>

namespace endoscan::cli {
namespace {

void print_results(const std::vector<MethodResult>& results) {
  std::printf("%-16s %9s %9s %9s %9s %9s %9s\n", "method", "MAE mm", "+- mm", "RMS mm", "bias mm", "density", "ms/pair");
  for (const MethodResult& r : results) {
    std::printf("%-16s %9.3f %9.3f %9.3f %9.3f %8.1f%% %9.1f\n", r.method.c_str(), r.depth.mae_mm, r.depth.mae_std_mm,
                r.depth.rms_mm, r.depth.bias_mm, 100.0 * r.depth.density, r.ms_per_pair);
  }
  std::printf("paper (Table I, ELAS, in-vivo cardiac): MAE 0.89 +- 0.70 mm\n");
}

int run_stereo_evaluation(const StereoEvaluationOptions& options, const std::string& json_path) {
  std::vector<MethodResult> results;
  if (core::Status s = evaluate_stereo(options, &results); !s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  print_results(results);
  if (json_path.empty()) return 0;
  std::ofstream out(json_path);
  out << stereo_results_json(options, results).dump(2) << '\n';
  if (!out) {
    std::fprintf(stderr, "error: cannot write '%s'\n", json_path.c_str());
    return 2;
  }
  return 0;
}

void add_evaluate_stereo(CLI::App& parent, Action* action) {
  auto options = std::make_shared<StereoEvaluationOptions>();
  auto json_path = std::make_shared<std::string>();
  CLI::App* cmd = parent.add_subcommand("stereo", "Surface depth error (mm) of ELAS and SGBM against the simulator's truth");
  cmd->add_option("--scenario", options->scenario_file, "Scenario file, e.g. config/sim/kidney_phantom.yaml")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--json", *json_path, "Write the results here as JSON");
  cmd->add_option("--calib", options->calibration_file, "Evaluate with this stereo calibration instead of the exact one");
  cmd->add_option("--pairs", options->pairs, "Noisy renders to average over")->check(CLI::Range(1, 1000));
  cmd->add_option("--disp-min", options->disp_min, "Smallest disparity, px")->check(CLI::NonNegativeNumber);
  cmd->add_option("--disp-max", options->disp_max, "Largest disparity, px")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", options->threads, "Matcher threads")->check(CLI::Range(1, 64));
  cmd->add_option("--methods", options->methods, "Any of elas, elas-middlebury, sgbm")->delimiter(',');
  cmd->callback([options, json_path, action] {
    *action = [options, json_path] { return run_stereo_evaluation(*options, *json_path); };
  });
}

}  // namespace

void add_evaluate_command(CLI::App& app, Action* action) {
  CLI::App* evaluate = app.add_subcommand("evaluate", "Measure accuracy against the simulator's ground truth");
  evaluate->require_subcommand(1);
  add_evaluate_stereo(*evaluate, action);
}

}  // namespace endoscan::cli
