#pragma once
/// @file servo_evaluation.hpp
/// `endoscan evaluate servo`: the paper's Table II in the simulator. Every trial plans one
/// trajectory like the paper's experiment (a global approach from a standby pose to a start pose,
/// then a local spiral or raster on the start pose's tangent plane, in free space in front of the
/// camera, as the paper's Table II trial) and follows it twice from the same start: with visual
/// servoing (VS: ServoLaw's visual mode on the KalmanPoseFilter's camera-only estimate, fed by the
/// marker tracker on rendered frames) and with kinematics only (KM: ServoLaw's kinematic mode on
/// the calibration). Commands go through the SafetySupervisor at 100 Hz; the world steps at 400 Hz
/// and the camera renders at 25 Hz, as the simulator does. At every control step the true tip
/// pose (world.T_camera_tip()) is compared with the desired one.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/waypoint.hpp"
#include "tracking_evaluation.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace endoscan::cli {

/// What to evaluate. Defaults: 5 trials, a 1.5 mm spiral at 1 mm/s after a 4 mm/s approach,
/// commands aimed 40 ms ahead, camera poses reaching the filter 20 ms after their frame, the
/// hand-eye calibration (T_E^M, T_C^B) in the scenario's ../calib folder (config/calib for
/// config/sim/*.yaml) and the probe tip T_M^D the bench knows exactly, as it knows the camera's
/// calibration (a probe_tip.yaml instead with probe_tip_file).
struct ServoEvaluationOptions {
  std::string scenario_file;
  int trials = 5;                         ///< in [1, 100]
  std::uint32_t seed = 1;                 ///< standby and start poses of the trials
  scan::Pattern pattern = scan::Pattern::kSpiral;  ///< kSpiral or kRaster
  double width_mm = 1.5;                  ///< local scan width w, in [0.2, 5]
  double scan_speed_mm_s = 1.0;           ///< local scan, in [0.1, 10]
  double approach_speed_mm_s = 4.0;       ///< global trajectory, in [0.1, 20]
  double angular_speed_deg_s = 10.0;      ///< at most, in [1, 90]
  double hover_mm = 3.0;                  ///< the approach pose above the start, in [0, 10]
  double min_approach_mm = 10.0;          ///< standby-to-start distance band, in [0, 30]
  double max_approach_mm = 20.0;          ///< in [min_approach_mm, 40]
  double lead_ms = 40.0;                  ///< commands aim this far ahead (arm lag), in [0, 200]
  double gain = 1.0;                      ///< VS gain, in [0.01, 1]
  double camera_latency_ms = 20.0;        ///< frame to filter, in [0, 200]
  double exposure_ms = 10.0;              ///< motion blur, in [0, 40]
  /// Empty: the scenario's ../calib/hand_eye.yaml; "nominal": the simulator's designed set-up.
  std::string hand_eye_file;
  std::string probe_tip_file;             ///< empty: the simulator's exact T_M^D
  /// The pose filter's acceleration psd (m^2/s^3, rad^2/s^3), in [1e-12, 1] and [1e-9, 10].
  /// The library's defaults (2e-8, 3e-5) suit a 1 mm/s scan; on the 4 mm/s, 10 deg/s approach
  /// they lag the camera by up to 1.4 mm and 3 deg, so VS followed the lag.
  double filter_psd_translation = 1e-4;
  double filter_psd_rotation = 1e-1;
  ScanWorkspace workspace;                ///< where standby and start poses are drawn
};

/// Errors of one mode over a set of control steps (population std).
struct ServoErrorStats {
  int steps = 0;
  double trans_mm_mean = 0.0, trans_mm_std = 0.0, trans_mm_max = 0.0;
  double rot_deg_mean = 0.0, rot_deg_std = 0.0, rot_deg_max = 0.0;
};

/// One run (one mode on one trial's trajectory).
struct ServoRunResult {
  ServoErrorStats errors;
  std::vector<double> trans_mm, rot_deg;  ///< per control step
  int frames = 0;            ///< camera frames rendered (VS)
  int tracked_frames = 0;    ///< with a valid marker pose (VS)
  int commands_sent = 0;     ///< servo_cp commands that passed or were clamped
  int commands_clamped = 0;
  int commands_held = 0;     ///< no command that step: no estimate yet, or the supervisor held
};

/// One trial: its trajectory and both runs on it.
struct ServoTrialResult {
  int trial = 0;  ///< from 1
  int waypoints = 0;
  double path_mm = 0.0;
  double duration_s = 0.0;
  ServoRunResult vs, km;
};

/// All trials, the totals over every control step of every trial, and how far the calibration
/// the runs used is from the simulator's truth.
struct ServoEvaluationResults {
  std::vector<ServoTrialResult> trials;
  ServoErrorStats total_vs, total_km;
  std::string hand_eye_file;
  std::string probe_tip_source;  ///< the file, or "exact"
  double T_marker_tip_error_mm = 0.0, T_marker_tip_error_deg = 0.0;
};

/// Runs the trials (see the file comment), calling `on_trial` after each. Errors: bad options,
/// a scenario or calibration that does not load, the arm refusing or faulting, the marker not
/// found at a standby pose.
core::Status evaluate_servo(const ServoEvaluationOptions& options, ServoEvaluationResults* results,
                            const std::function<void(const ServoTrialResult&)>& on_trial = {});

/// The results as `--json` writes them: {"trials":[{"trial","vs":{...},"km":{...}}, ...],
/// "total":{"vs":{trans_mm_mean, trans_mm_std, rot_deg_mean, rot_deg_std, ...},"km":{...}}},
/// beside them "scenario", "seed", "options", "calibration" and the paper's figures ("paper").
nlohmann::json servo_results_json(const ServoEvaluationOptions& options, const ServoEvaluationResults& results);

/// Table II of the paper (Zhang et al.): the totals over all trials.
struct PaperTableII {
  static constexpr double vs_trans_mm = 0.211;
  static constexpr double vs_rot_deg = 1.23;
  static constexpr double km_trans_mm = 0.63;
  static constexpr double km_rot_deg = 3.6;
};

}  // namespace endoscan::cli
