#pragma once
/// @file stereo_evaluation.hpp
/// `endoscan evaluate stereo`: surface depth error against the simulator's ground truth.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/depth_error.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace endoscan::cli {

/// What to evaluate. Defaults: the rectification from the simulator's own camera_info
/// (exact), five noisy renders of the tissue, ELAS (robotics) and SGBM side by side.
struct StereoEvaluationOptions {
  std::string scenario_file;
  std::string calibration_file;  ///< empty: the sim's camera_info; else a calibration to test
  int pairs = 5;
  int disp_min = 0;
  int disp_max = 127;
  int threads = 1;
  std::vector<std::string> methods{"elas", "sgbm"};  ///< "elas", "elas-middlebury", "sgbm"
};

/// One method's figures over all pairs.
struct MethodResult {
  std::string method;
  stereo::DepthErrorStats depth;  ///< along each pixel's true line of sight, mm
  double ms_per_pair = 0.0;       ///< median matching time (rectification not included)
};

/// Renders `pairs` tissue-only stereo pairs of the scenario's world, reconstructs each with
/// every method, and measures each estimated point's depth against the true surface on the
/// same line of sight: the point is projected into the true left camera and compared with
/// the rendered depth there. So a calibration's error (a wrong focal length or baseline)
/// shows as it would on a real scope, as a depth offset.
core::Status evaluate_stereo(const StereoEvaluationOptions& options, std::vector<MethodResult>* results);

/// The results as the JSON `--json` writes (one object per method, plus the paper's figure).
nlohmann::json stereo_results_json(const StereoEvaluationOptions& options,
                                   const std::vector<MethodResult>& results);

}  // namespace endoscan::cli
