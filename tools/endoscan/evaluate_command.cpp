// `endoscan evaluate`: accuracy against the simulator's ground truth.
#include "commands.hpp"
#include "hand_eye_evaluation.hpp"
#include "stereo_evaluation.hpp"
#include "tracking_evaluation.hpp"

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

/// Writes `json` to `path` (nothing when empty); false, with the error printed, if it cannot.
bool write_json(const nlohmann::json& json, const std::string& path) {
  if (path.empty()) return true;
  std::ofstream out(path);
  out << json.dump(2) << '\n';
  if (out) return true;
  std::fprintf(stderr, "error: cannot write '%s'\n", path.c_str());
  return false;
}

void print_tracking(const TrackingResults& results) {
  std::printf("%-8s %8s %8s %8s %8s %8s %8s %8s %7s %8s\n", "mode", "mean mm", "med mm", "p95 mm", "mean deg",
              "med deg", "p95 deg", "detected", "wrong", "ms/frame");
  for (const TrackingModeResult* r : {&results.mono, &results.stereo}) {
    std::printf("%-8s %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %7.1f%% %7d %8.2f%s\n", r->mode.c_str(), r->trans_mm_mean,
                r->trans_mm_median, r->trans_mm_p95, r->rot_deg_mean, r->rot_deg_median, r->rot_deg_p95,
                100.0 * r->detection_rate, r->wrong_poses, r->ms_per_frame,
                r == &results.by_default() ? "  (default)" : "");
  }
  std::printf("%d frames, marker in view on %d; path %.0f mm, marker up to %.1f mm/s, wrist up to %.1f deg\n",
              results.mono.frames, results.mono.frames_with_marker, results.path_mm, results.max_speed_mm_s,
              results.max_wrist_deg);
}

int run_tracking_evaluation(const TrackingEvaluationOptions& options, const std::string& json_path) {
  TrackingResults results;
  if (core::Status s = evaluate_tracking(options, &results); !s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  print_tracking(results);
  return write_json(tracking_results_json(options, results), json_path) ? 0 : 2;
}

void add_evaluate_tracking(CLI::App& parent, Action* action) {
  auto options = std::make_shared<TrackingEvaluationOptions>();
  auto json_path = std::make_shared<std::string>();
  CLI::App* cmd = parent.add_subcommand(
      "tracking", "Marker pose error (mm, deg) of the mono and stereo tracker while the arm scans, against the truth");
  cmd->add_option("--scenario", options->scenario_file, "Scenario file, e.g. config/sim/kidney_phantom.yaml")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--json", *json_path, "Write the results here as JSON");
  cmd->add_option("--frames", options->frames, "Camera frames at 25 Hz")->check(CLI::Range(10, 10000));
  cmd->add_option("--exposure-ms", options->exposure_ms, "Shutter open time (motion blur)")->check(CLI::Range(0.0, 40.0));
  cmd->add_option("--seed", options->seed, "Seed of the scan path's waypoints");
  cmd->callback([options, json_path, action] {
    *action = [options, json_path] { return run_tracking_evaluation(*options, *json_path); };
  });
}

void print_hand_eye(const HandEyeEvaluationResults& results) {
  std::printf("%-26s %8s %8s %8s %8s %8s %8s %6s\n", "T_C^M of", "MAE mm", "+- mm", "RMSE mm", "MAE deg", "+- deg",
              "RMSE deg", "poses");
  const auto row = [](const char* name, const marker::PoseErrorStats& s) {
    std::printf("%-26s %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %6d\n", name, s.trans_mm_mae, s.trans_mm_std,
                s.trans_mm_rmse, s.rot_deg_mae, s.rot_deg_std, s.rot_deg_rmse, s.count);
  };
  row("kinematics + hand-eye", results.prediction);
  row("tracker alone (test)", results.tracker);
  row("tracker alone (calib.)", results.calibration_tracker);
  std::printf("paper (Table III, hand-eye): 1.33 +- 0.78 mm, 0.64 +- 0.37 deg\n");
  std::printf("calibration: %d poses (%d skipped), residual %.3f mm, %.3f deg RMS\n", results.calibration.samples,
              results.calibration_poses_skipped, results.calibration.residual_trans_mm_rms,
              results.calibration.residual_rot_deg_rms);
}

int run_hand_eye_evaluation(const HandEyeEvaluationOptions& options, const std::string& json_path) {
  HandEyeEvaluationResults results;
  if (core::Status s = evaluate_hand_eye(options, &results); !s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  print_hand_eye(results);
  return write_json(hand_eye_results_json(options, results), json_path) ? 0 : 2;
}

void add_evaluate_hand_eye(CLI::App& parent, Action* action) {
  auto options = std::make_shared<HandEyeEvaluationOptions>();
  auto json_path = std::make_shared<std::string>();
  CLI::App* cmd = parent.add_subcommand(
      "hand-eye", "Hand-eye calibration in the simulator, then the marker pose predicted from kinematics vs the truth");
  cmd->add_option("--scenario", options->scenario_file, "Scenario file, e.g. config/sim/kidney_phantom.yaml")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--json", *json_path, "Write the results here as JSON");
  cmd->add_option("--poses", options->pose_set.count, "Calibration poses")->check(CLI::Range(4, 200));
  cmd->add_option("--test-poses", options->test_poses, "Test poses in the scan workspace")->check(CLI::Range(1, 500));
  cmd->add_option("--frames-per-pose", options->frames_per_pose, "Tracked frames averaged at each pose")
      ->check(CLI::Range(1, 25));
  cmd->add_option("--seed", options->seed, "Seed of the test poses");
  cmd->callback([options, json_path, action] {
    *action = [options, json_path] { return run_hand_eye_evaluation(*options, *json_path); };
  });
}

}  // namespace

void add_evaluate_command(CLI::App& app, Action* action) {
  CLI::App* evaluate = app.add_subcommand("evaluate", "Measure accuracy against the simulator's ground truth");
  evaluate->require_subcommand(1);
  add_evaluate_stereo(*evaluate, action);
  add_evaluate_tracking(*evaluate, action);
  add_evaluate_hand_eye(*evaluate, action);
}

}  // namespace endoscan::cli
