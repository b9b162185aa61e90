#include "hand_eye_evaluation.hpp"

#include "endoscan/core/logging.hpp"
#include "endoscan/marker/marker_tracker.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <random>

namespace endoscan::cli {
namespace {

using Eigen::Isometry3d;

constexpr double kFramePeriodS = 0.04;  // 25 Hz camera
constexpr double kServoPeriodS = 0.01;  // 100 Hz arm
constexpr int kMinVisibleDots = 6;      // the marker counts as in view for a test pose

/// Mean translation and the rotation nearest (Frobenius) to the mean rotation matrix.
Isometry3d average_pose(const std::vector<Isometry3d>& poses) {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation_sum = Eigen::Matrix3d::Zero();
  for (const Isometry3d& pose : poses) {
    translation += pose.translation();
    rotation_sum += pose.linear();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(rotation_sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
  fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  Isometry3d out = Isometry3d::Identity();
  out.linear() = svd.matrixU() * fix * svd.matrixV().transpose();
  out.translation() = translation / static_cast<double>(std::max<std::size_t>(1, poses.size()));
  return out;
}

/// One still pose: what the tracker and the arm reported, and the truth.
struct PoseCapture {
  bool tracked = false;
  Isometry3d T_camera_marker_tracked = Isometry3d::Identity();
  Isometry3d T_base_ee_measured = Isometry3d::Identity();
  Isometry3d T_camera_marker_truth = Isometry3d::Identity();
  int visible_dots = 0;  ///< left image, last frame
};

void step_for(sim::World& world, double duration_s) {
  const auto steps = std::lround(duration_s / kServoPeriodS);
  for (long i = 0; i < steps; ++i) world.step(kServoPeriodS);
}

/// Tracks the still marker on `frames` renders 40 ms apart (a fresh tracker, as after a
/// move it must detect anyway) and averages the valid poses and the measured_cp readings.
core::Status track_still(SimBench& bench, int frames, PoseCapture* capture) {
  sim::World& world = *bench.world;
  marker::MarkerTracker tracker;
  if (core::Status s = tracker.init(*bench.marker, bench.calibration, marker::TrackerOptions{}); !s) {
    return core::Status::error("marker tracker: " + s.message());
  }
  std::vector<Isometry3d> tracked, measured;
  for (int f = 0; f < frames; ++f) {
    step_for(world, kFramePeriodS);
    const sim::StereoFrame frame = world.render_stereo(world.T_camera_tip());
    const marker::MarkerObservation observation = tracker.track(frame.left_bgr, frame.right_bgr);
    if (observation.pose_valid()) tracked.push_back(observation.T_camera_marker);
    measured.push_back(world.psm().measured_cp());
    capture->visible_dots = static_cast<int>(std::count_if(frame.left_dots.begin(), frame.left_dots.end(),
                                                           [](const sim::MarkerDotTruth& d) { return d.visible; }));
  }
  capture->tracked = !tracked.empty();
  if (capture->tracked) capture->T_camera_marker_tracked = average_pose(tracked);
  capture->T_base_ee_measured = average_pose(measured);
  capture->T_camera_marker_truth = world.T_camera_marker();
  return core::Status::ok();
}

core::Status capture_at(SimBench& bench, const Isometry3d& T_base_ee, const HandEyeEvaluationOptions& options,
                        PoseCapture* capture) {
  const sim::PsmCommandResult command = bench.world->psm().move_cp(T_base_ee);
  if (!command.applied()) return core::Status::error("move_cp refused: " + command.reason);
  if (core::Status s = wait_until_still(*bench.world, options.settle_s); !s) return s;
  return track_still(bench, options.frames_per_pose, capture);
}

core::Status validate(const HandEyeEvaluationOptions& options) {
  if (core::Status s = marker::validate_pose_set_options(options.pose_set); !s) return s;
  if (options.test_poses < 1 || options.test_poses > 500) {
    return core::Status::error("--test-poses must be in [1, 500], got " + std::to_string(options.test_poses));
  }
  if (options.frames_per_pose < 1 || options.frames_per_pose > 25) {
    return core::Status::error("--frames-per-pose must be in [1, 25], got " + std::to_string(options.frames_per_pose));
  }
  if (!(options.settle_s >= 0.0 && options.settle_s <= 5.0)) {
    return core::Status::error("--settle-s must be in [0, 5] s, got " + std::to_string(options.settle_s));
  }
  return core::Status::ok();
}

/// Drives the hand-eye pose set, tracks each pose, solves.
core::Status calibrate(SimBench& bench, const HandEyeEvaluationOptions& options, HandEyeEvaluationResults* results) {
  const std::vector<Isometry3d> poses = marker::hand_eye_pose_set(bench.T_base_ee_centre, options.pose_set);
  std::vector<marker::HandEyeSample> samples;
  std::vector<Isometry3d> tracked, truth;
  for (const Isometry3d& pose : poses) {
    PoseCapture capture;
    if (core::Status s = capture_at(bench, pose, options, &capture); !s) return s;
    if (!capture.tracked) {
      ++results->calibration_poses_skipped;
      continue;
    }
    samples.push_back({capture.T_base_ee_measured, capture.T_camera_marker_tracked});
    tracked.push_back(capture.T_camera_marker_tracked);
    truth.push_back(capture.T_camera_marker_truth);
  }
  results->calibration_tracker = marker::pose_error_stats(tracked, truth);
  if (core::Status s = marker::solve_hand_eye(samples, &results->calibration); !s) {
    return core::Status::error("hand-eye solve on " + std::to_string(samples.size()) + " of " +
                               std::to_string(poses.size()) + " poses: " + s.message());
  }
  return core::Status::ok();
}

/// Random workspace poses with the marker in view: the kinematic prediction against the truth.
core::Status test(SimBench& bench, const HandEyeEvaluationOptions& options, HandEyeEvaluationResults* results) {
  std::mt19937 random(options.seed);
  std::vector<Isometry3d> predicted, truth, tracked, tracked_truth;
  const int max_attempts = 3 * options.test_poses;
  for (int attempt = 0; attempt < max_attempts && static_cast<int>(truth.size()) < options.test_poses; ++attempt) {
    PoseCapture capture;
    const Isometry3d goal = workspace_pose(bench, options.workspace, random);
    if (core::Status s = capture_at(bench, goal, options, &capture); !s) return s;
    if (capture.visible_dots < kMinVisibleDots) {
      ++results->test_poses_skipped;
      continue;
    }
    predicted.push_back(marker::predict_camera_marker(results->calibration, capture.T_base_ee_measured));
    truth.push_back(capture.T_camera_marker_truth);
    if (!capture.tracked) continue;
    tracked.push_back(capture.T_camera_marker_tracked);
    tracked_truth.push_back(capture.T_camera_marker_truth);
  }
  if (2 * static_cast<int>(truth.size()) < options.test_poses) {
    return core::Status::error("only " + std::to_string(truth.size()) + " of " + std::to_string(options.test_poses) +
                               " test poses had the marker in view; shrink the workspace");
  }
  results->prediction = marker::pose_error_stats(predicted, truth);
  results->tracker = marker::pose_error_stats(tracked, tracked_truth);
  return core::Status::ok();
}

/// The solved transforms against the simulator's true T_E^M and T_C^B.
void compare_with_truth(const sim::World& world, HandEyeEvaluationResults* results) {
  const Isometry3d T_ee_marker_truth = world.T_ee_tip() * world.instrument().T_M_D().inverse();
  const Isometry3d& T_camera_base_truth = world.config().T_camera_base;
  const marker::HandEyeResult& c = results->calibration;
  results->T_ee_marker_error_mm = marker::translation_error_mm(c.T_ee_marker, T_ee_marker_truth);
  results->T_ee_marker_error_deg = marker::rotation_error_deg(c.T_ee_marker, T_ee_marker_truth);
  results->T_camera_base_error_mm = marker::translation_error_mm(c.T_camera_base, T_camera_base_truth);
  results->T_camera_base_error_deg = marker::rotation_error_deg(c.T_camera_base, T_camera_base_truth);
}

nlohmann::json stats_json(const marker::PoseErrorStats& s) {
  return {{"trans_mm_mae", s.trans_mm_mae}, {"trans_mm_std", s.trans_mm_std}, {"trans_mm_rmse", s.trans_mm_rmse},
          {"rot_deg_mae", s.rot_deg_mae},   {"rot_deg_std", s.rot_deg_std},   {"rot_deg_rmse", s.rot_deg_rmse},
          {"count", s.count}};
}

}  // namespace

core::Status evaluate_hand_eye(const HandEyeEvaluationOptions& options, HandEyeEvaluationResults* results) {
  if (core::Status s = validate(options); !s) return s;
  SimBench bench;
  if (core::Status s = open_sim_bench(options.scenario_file, &bench); !s) return s;
  *results = HandEyeEvaluationResults{};
  auto log = core::logger("evaluate");
  if (core::Status s = calibrate(bench, options, results); !s) return s;
  log->info("hand-eye calibrated on {} poses: residual {:.3f} mm, {:.3f} deg RMS", results->calibration.samples,
            results->calibration.residual_trans_mm_rms, results->calibration.residual_rot_deg_rms);
  if (core::Status s = test(bench, options, results); !s) return s;
  compare_with_truth(*bench.world, results);
  return core::Status::ok();
}

nlohmann::json hand_eye_results_json(const HandEyeEvaluationOptions& options, const HandEyeEvaluationResults& results) {
  nlohmann::json out = stats_json(results.prediction);
  out.erase("count");
  out["scenario"] = options.scenario_file;
  out["calibration_poses"] = results.calibration.samples;
  out["calibration_poses_skipped"] = results.calibration_poses_skipped;
  out["test_poses"] = results.prediction.count;
  out["test_poses_skipped"] = results.test_poses_skipped;
  out["frames_per_pose"] = options.frames_per_pose;
  out["seed"] = options.seed;
  out["calibration"] = {{"residual_trans_mm_rms", results.calibration.residual_trans_mm_rms},
                        {"residual_rot_deg_rms", results.calibration.residual_rot_deg_rms},
                        {"T_ee_marker_error_mm", results.T_ee_marker_error_mm},
                        {"T_ee_marker_error_deg", results.T_ee_marker_error_deg},
                        {"T_camera_base_error_mm", results.T_camera_base_error_mm},
                        {"T_camera_base_error_deg", results.T_camera_base_error_deg},
                        {"tracker", stats_json(results.calibration_tracker)}};
  out["tracker"] = stats_json(results.tracker);
  out["paper"] = {{"trans_mm", 1.33}, {"trans_mm_std", 0.78}, {"rot_deg", 0.64}, {"rot_deg_std", 0.37},
                  {"source", "Table III, hand-eye calibration (dVRK kinematics + marker)"}};
  return out;
}

}  // namespace endoscan::cli
