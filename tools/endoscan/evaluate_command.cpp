// `endoscan evaluate`: accuracy against the simulator's ground truth.
#include "commands.hpp"
#include "hand_eye_evaluation.hpp"
#include "scan_evaluation.hpp"
#include "servo_evaluation.hpp"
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

void print_servo(const ServoEvaluationResults& results) {
  std::printf("%-6s %17s %17s %17s %17s %7s\n", "trial", "VS mm (+- std)", "VS deg (+- std)", "KM mm (+- std)",
              "KM deg (+- std)", "steps");
  const auto row = [](const std::string& name, const ServoErrorStats& vs, const ServoErrorStats& km) {
    std::printf("%-6s %8.3f +- %5.3f %8.3f +- %5.3f %8.3f +- %5.3f %8.3f +- %5.3f %7d\n", name.c_str(),
                vs.trans_mm_mean, vs.trans_mm_std, vs.rot_deg_mean, vs.rot_deg_std, km.trans_mm_mean, km.trans_mm_std,
                km.rot_deg_mean, km.rot_deg_std, vs.steps);
  };
  for (const ServoTrialResult& t : results.trials) row(std::to_string(t.trial), t.vs.errors, t.km.errors);
  row("total", results.total_vs, results.total_km);
  std::printf("paper (Table II): VS %.3f mm, %.2f deg; KM %.2f mm, %.1f deg\n", PaperTableII::vs_trans_mm,
              PaperTableII::vs_rot_deg, PaperTableII::km_trans_mm, PaperTableII::km_rot_deg);
}

int run_servo_evaluation(const ServoEvaluationOptions& options, const std::string& json_path) {
  ServoEvaluationResults results;
  const auto progress = [&options](const ServoTrialResult& t) {
    std::fprintf(stderr, "trial %d/%d: %.1f mm in %.1f s; VS %.3f mm %.2f deg, KM %.3f mm %.2f deg\n", t.trial,
                 options.trials, t.path_mm, t.duration_s, t.vs.errors.trans_mm_mean, t.vs.errors.rot_deg_mean,
                 t.km.errors.trans_mm_mean, t.km.errors.rot_deg_mean);
  };
  if (core::Status s = evaluate_servo(options, &results, progress); !s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  print_servo(results);
  return write_json(servo_results_json(options, results), json_path) ? 0 : 2;
}

void add_evaluate_servo(CLI::App& parent, Action* action) {
  auto options = std::make_shared<ServoEvaluationOptions>();
  auto json_path = std::make_shared<std::string>();
  auto pattern = std::make_shared<std::string>("spiral");
  CLI::App* cmd = parent.add_subcommand(
      "servo", "Table II: the tip's error (mm, deg) following a scan with visual servoing and kinematics only");
  cmd->add_option("--scenario", options->scenario_file, "Scenario file, e.g. config/sim/kidney_phantom.yaml")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--json", *json_path, "Write the results here as JSON");
  cmd->add_option("--trials", options->trials, "Trials, each followed with VS and with KM")->check(CLI::Range(1, 100));
  cmd->add_option("--seed", options->seed, "Seed of the trials' standby and start poses");
  cmd->add_option("--pattern", *pattern, "Local scan: spiral or raster")->check(CLI::IsMember({"spiral", "raster"}));
  cmd->add_option("--width-mm", options->width_mm, "Local scan width")->check(CLI::Range(0.2, 5.0));
  cmd->add_option("--scan-speed-mm-s", options->scan_speed_mm_s, "Local scan speed")->check(CLI::Range(0.1, 10.0));
  cmd->add_option("--approach-speed-mm-s", options->approach_speed_mm_s, "Global trajectory speed")
      ->check(CLI::Range(0.1, 20.0));
  cmd->add_option("--hover-mm", options->hover_mm, "Approach pose above the start")->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--min-approach-mm", options->min_approach_mm, "Standby to start, at least");
  cmd->add_option("--max-approach-mm", options->max_approach_mm, "Standby to start, at most");
  cmd->add_option("--exposure-ms", options->exposure_ms, "Camera shutter (motion blur)")->check(CLI::Range(0.0, 40.0));
  cmd->add_option("--lead-ms", options->lead_ms, "Commands aim this far ahead on the path")
      ->check(CLI::Range(0.0, 200.0));
  cmd->add_option("--gain", options->gain, "VS gain")->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--camera-latency-ms", options->camera_latency_ms, "Frame to pose filter")
      ->check(CLI::Range(0.0, 200.0));
  cmd->add_option("--hand-eye", options->hand_eye_file,
                  "T_E^M and T_C^B file, or 'nominal' (default: the scenario's ../calib/hand_eye.yaml)");
  cmd->add_option("--filter-psd-translation", options->filter_psd_translation, "Pose filter acceleration psd, m^2/s^3")
      ->check(CLI::Range(1e-12, 1.0));
  cmd->add_option("--filter-psd-rotation", options->filter_psd_rotation, "Pose filter acceleration psd, rad^2/s^3")
      ->check(CLI::Range(1e-9, 10.0));
  cmd->add_option("--probe-tip", options->probe_tip_file, "T_M^D from this file (default: the simulator's exact one)");
  cmd->callback([options, json_path, pattern, action] {
    options->pattern = *scan::parse_scan_pattern(*pattern);
    *action = [options, json_path] { return run_servo_evaluation(*options, *json_path); };
  });
}

void print_patterns(const PatternsResults& results) {
  std::printf("%-7s %-8s %8s %9s %8s %9s %5s %8s %5s %17s %17s\n", "pattern", "state", "time s", "revisit s",
              "path mm", "coverage", "gaps", "gap um", "revs", "reversal um (max)", "elsewhere um (max)");
  for (const PatternMetrics& m : results.patterns) {
    std::printf("%-7s %-8s %8.1f %9.1f %8.2f %8.2f%% %5d %8.1f %5d %8.1f (%6.1f) %8.1f (%6.1f)\n", m.pattern.c_str(),
                m.final_state.c_str(), m.local_time_s, m.revisit_time_s, m.path_length_mm,
                100.0 * m.coverage.covered_fraction,
                m.coverage.gap_count, m.coverage.largest_gap_um, m.reversals, m.reversal_dev_um_mean,
                m.reversal_dev_um_max, m.other_dev_um_mean, m.other_dev_um_max);
  }
  std::printf("coverage from the true tip at valid mosaic shifts; deviation = true tip vs desired, in plane\n");
}

int run_patterns_evaluation(const ScanEvaluationOptions& options, const std::string& json_path) {
  PatternsResults results;
  if (core::Status s = evaluate_patterns(options, &results); !s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  print_patterns(results);
  return write_json(patterns_json(options, results), json_path) ? 0 : 2;
}

/// The options both scan evaluations share.
void add_scan_evaluation_options(CLI::App* cmd, ScanEvaluationOptions* options) {
  cmd->add_option("--launch", options->launch_file, "Launch file to start (its params paths are made absolute)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--scenario", options->scenario_file, "The sim's params instead of the launch's")
      ->check(CLI::ExistingFile);
  cmd->add_option("--target-px", options->target_px, "Target pixel U,V on the left image")->delimiter(',')->expected(2)
      ->check(CLI::Range(0.0, 10000.0));
  cmd->add_option("--width-mm", options->width_mm, "Scan width, mm")->check(CLI::Range(0.2, 5.0));
  cmd->add_option("--scan-timeout-s", options->scan_timeout_s, "Give up on a region after this long")
      ->check(CLI::Range(1.0, 7200.0));
  cmd->add_option("--keep-dir", options->keep_dir, "Run in this folder and keep it (launch log, out/mosaics)");
}

void add_evaluate_patterns(CLI::App& parent, Action* action) {
  auto options = std::make_shared<ScanEvaluationOptions>();
  auto json_path = std::make_shared<std::string>();
  CLI::App* cmd = parent.add_subcommand(
      "patterns", "Spiral against raster on the simulator: time, coverage from the true tip, gaps, backlash");
  add_scan_evaluation_options(cmd, options.get());
  cmd->add_option("--json", *json_path, "Write the results here as JSON");
  cmd->callback([options, json_path, action] {
    *action = [options, json_path] { return run_patterns_evaluation(*options, *json_path); };
  });
}

void print_mosaic_accuracy(const MosaicAccuracyResults& results) {
  std::printf("%-8s %-8s %8s %8s %8s %7s %9s %18s\n", "region", "state", "RMS um", "max um", "features", "lines",
              "free scale", "centre offset um");
  for (const MosaicScan& s : results.scans) {
    std::printf("%-8s %-8s %8.1f %8.1f %8d %3d+%-3d %9.4f %8.1f %8.1f\n", s.region_id.c_str(), s.final_state.c_str(),
                s.fit.rms_um, s.fit.max_um, s.fit.features, s.fit.lines_u, s.fit.lines_v, s.fit.scale,
                s.centre_offset_um.x(), s.centre_offset_um.y());
  }
  std::printf("grid: RMS %.1f um, max %.1f um (paper: about 60 um; target <= 30 um)\n", results.grid_rms_um,
              results.grid_max_um);
  if (results.repeat_scans == 0) return;  // saved mosaics: no track to compare
  std::printf("repeatability over %d scans: the imaged areas' true centres lie %.1f um from their mean (max %.1f), "
              "spread %.1f um (paper: 50-150 um)\n",
              results.repeat_scans, results.repeat_dev_um_mean, results.repeat_dev_um_max, results.repeat_spread_um);
}

int run_mosaic_accuracy_evaluation(const ScanEvaluationOptions& options, const std::string& saved_dir,
                                   const std::string& json_path) {
  MosaicAccuracyResults results;
  const core::Status s = saved_dir.empty() ? evaluate_mosaic_accuracy(options, &results)
                                           : evaluate_saved_mosaics(saved_dir, options.width_mm, &results);
  if (!s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  print_mosaic_accuracy(results);
  return write_json(mosaic_accuracy_json(options, results), json_path) ? 0 : 2;
}

void add_evaluate_mosaic_accuracy(CLI::App& parent, Action* action) {
  auto options = std::make_shared<ScanEvaluationOptions>(mosaic_accuracy_defaults());
  auto json_path = std::make_shared<std::string>();
  CLI::App* cmd = parent.add_subcommand(
      "mosaic-accuracy", "Raster mosaics of the grid phantom against its true layout (um), and their repeatability");
  add_scan_evaluation_options(cmd, options.get());
  cmd->add_option("--scans", options->scans, "Scans to the same target (separate regions)")->check(CLI::Range(1, 20));
  auto saved_dir = std::make_shared<std::string>();
  cmd->add_option("--saved", *saved_dir,
                  "Fit the mosaic_*.png already in this folder (a mosaicker's save_dir) instead of scanning")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--json", *json_path, "Write the results here as JSON");
  cmd->callback([options, saved_dir, json_path, action] {
    *action = [options, saved_dir, json_path] { return run_mosaic_accuracy_evaluation(*options, *saved_dir, *json_path); };
  });
}

}  // namespace

void add_evaluate_command(CLI::App& app, Action* action) {
  CLI::App* evaluate = app.add_subcommand("evaluate", "Measure accuracy against the simulator's ground truth");
  evaluate->require_subcommand(1);
  add_evaluate_stereo(*evaluate, action);
  add_evaluate_tracking(*evaluate, action);
  add_evaluate_hand_eye(*evaluate, action);
  add_evaluate_servo(*evaluate, action);
  add_evaluate_patterns(*evaluate, action);
  add_evaluate_mosaic_accuracy(*evaluate, action);
}

}  // namespace endoscan::cli
