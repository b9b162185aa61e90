#pragma once
/// @file hand_eye_evaluation.hpp
/// `endoscan evaluate hand-eye`: the paper's Table III protocol in the simulator. Calibrate T_E^M
/// and T_C^B from tracked marker poses and measured_cp, then predict the marker's pose from the
/// kinematics alone at other poses and compare it with the truth.

#include "endoscan/core/status.hpp"
#include "endoscan/marker/hand_eye.hpp"
#include "endoscan/marker/pose_errors.hpp"
#include "endoscan/marker/pose_set.hpp"
#include "tracking_evaluation.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace endoscan::cli {

/// What to evaluate. Defaults: the 12-pose hand-eye set (tilts up to 20 deg, rolls up to 30 deg,
/// offsets up to 8 mm) around the centre pose, 20 test poses drawn from the scan workspace, each
/// pose held 0.5 s after its move_cp and its marker tracked on 3 still frames (averaged), seed 1.
struct HandEyeEvaluationOptions {
  std::string scenario_file;
  marker::PoseSetOptions pose_set;  ///< count = calibration poses; its seed draws the set
  int test_poses = 20;              ///< in [1, 500]
  int frames_per_pose = 3;          ///< in [1, 25], 40 ms apart
  double settle_s = 0.5;            ///< in [0, 5]: the servo's lag and backlash die out
  std::uint32_t seed = 1;           ///< the test poses (the pose set uses pose_set.seed)
  ScanWorkspace workspace;
};

/// The calibration, its residuals and its accuracy. `prediction` is Table III's figure:
/// T_C^B * measured_cp * T_E^M against world.T_camera_marker() at the test poses. `tracker` is
/// the tracked marker pose alone against the same truth (where the tracker found it), and
/// `calibration_tracker` the same at the calibration poses. The T_*_error figures compare the
/// solved transforms with the simulator's (they absorb the arm's kinematic error, so they
/// need not be zero for the prediction to be right).
struct HandEyeEvaluationResults {
  marker::HandEyeResult calibration;
  int calibration_poses_skipped = 0;  ///< marker not tracked there
  int test_poses_skipped = 0;         ///< fewer than 6 dots truly visible there
  marker::PoseErrorStats prediction;
  marker::PoseErrorStats tracker;
  marker::PoseErrorStats calibration_tracker;
  double T_ee_marker_error_mm = 0.0, T_ee_marker_error_deg = 0.0;
  double T_camera_base_error_mm = 0.0, T_camera_base_error_deg = 0.0;
};

/// Runs the protocol on the scenario's world. Errors: bad options, a scenario that does not
/// load, a pose the arm refuses, too few tracked calibration poses, a failed solve, fewer
/// test poses with the marker in view than half of those asked for.
core::Status evaluate_hand_eye(const HandEyeEvaluationOptions& options, HandEyeEvaluationResults* results);

/// The results as `--json` writes them: Table III's six figures of the prediction at the top,
/// calibration_poses, test_poses, the paper's figures, the calibration's residuals and the
/// tracker-alone errors.
nlohmann::json hand_eye_results_json(const HandEyeEvaluationOptions& options, const HandEyeEvaluationResults& results);

}  // namespace endoscan::cli
