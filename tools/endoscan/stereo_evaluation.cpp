#include "stereo_evaluation.hpp"

#include "endoscan/core/logging.hpp"
#include "endoscan/core/params.hpp"
#include "endoscan/sim/world.hpp"
#include "endoscan/stereo/stereo_reconstructor.hpp"
#include "scenario.hpp"
#include "sim_calibration.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <memory>

namespace endoscan::cli {
namespace {

core::Status load_world(const std::string& scenario_file, std::unique_ptr<sim::World>* world) {
  try {
    core::Params params = core::ParameterFiles::load({scenario_file}).for_node("sim");
    sim::SimRates rates;
    const sim::WorldConfig config = sim::declare_scenario(params, &rates);
    params.check_all_declared();
    *world = std::make_unique<sim::World>(config);
  } catch (const std::exception& error) {
    return core::Status::error(error.what());
  }
  return core::Status::ok();
}

core::Status calibration_for(const StereoEvaluationOptions& options, const sim::World& world,
                             stereo::StereoCalibration* calibration) {
  if (!options.calibration_file.empty()) return stereo::read_stereo_calibration(options.calibration_file, calibration);
  *calibration = sim::exact_calibration(world.camera());
  return core::Status::ok();
}

core::Status matcher_options(const std::string& method, const StereoEvaluationOptions& options,
                             stereo::ReconstructionOptions* out) {
  // "elas-middlebury" is ELAS with the other preset, so both ELAS sets run side by side.
  const bool middlebury = method == "elas-middlebury";
  if (core::Status s = stereo::parse_matcher_method(middlebury ? "elas" : method, &out->matcher.method); !s) {
    return core::Status::error("unknown method '" + method + "' (elas, elas-middlebury, sgbm)");
  }
  out->matcher.preset = middlebury ? "middlebury" : "robotics";
  out->matcher.disp_min = options.disp_min;
  out->matcher.disp_max = options.disp_max;
  out->matcher.threads = options.threads;
  return core::Status::ok();
}

/// True depth (m) at a raw left pixel, bilinear; 0 unless all four neighbours are tissue.
double true_depth_at(const cv::Mat& depth_m, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= depth_m.cols || v0 + 1 >= depth_m.rows) return 0.0;
  const double a = depth_m.at<float>(v0, u0), b = depth_m.at<float>(v0, u0 + 1);
  const double c = depth_m.at<float>(v0 + 1, u0), d = depth_m.at<float>(v0 + 1, u0 + 1);
  if (!(a > 0 && b > 0 && c > 0 && d > 0)) return 0.0;
  const double fu = u - u0, fv = v - v0;
  return (a * (1 - fu) + b * fu) * (1 - fv) + (c * (1 - fu) + d * fu) * fv;
}

/// Signed depth errors (mm) of every valid disparity, along the true line of sight, and
/// the number of rectified pixels whose line of sight meets the tissue (the density's base).
int collect_errors(const stereo::Reconstruction& rec, const stereo::StereoReconstructor& reconstructor,
                   const cv::Matx33d& camera_from_rectified, const sim::CameraModel& true_left,
                   const cv::Mat& depth_m, std::vector<double>* errors_mm) {
  const cv::Matx34d& P = reconstructor.rectifier().P_left();
  cv::Mat xyz;
  cv::reprojectImageTo3D(rec.disparity_px, xyz, cv::Mat(reconstructor.rectifier().Q()), false, CV_32F);
  int with_truth = 0;
  for (int row = 0; row < xyz.rows; ++row) {
    for (int col = 0; col < xyz.cols; ++col) {
      const cv::Vec3d ray = camera_from_rectified * cv::Vec3d((col - P(0, 2)) / P(0, 0), (row - P(1, 2)) / P(1, 1), 1.0);
      const auto pixel = true_left.project(sim::Vec3(ray[0], ray[1], ray[2]));
      const double truth_m = pixel ? true_depth_at(depth_m, pixel->x(), pixel->y()) : 0.0;
      if (!(truth_m > 0.0)) continue;
      ++with_truth;
      if (!(rec.disparity_px.at<float>(row, col) > 0.0F)) continue;
      const cv::Vec3d p = camera_from_rectified * cv::Vec3d(xyz.at<cv::Vec3f>(row, col));
      // p lies on this pixel's ray, whose true surface point has depth truth_m.
      if (std::isfinite(p[2])) errors_mm->push_back((p[2] - truth_m) * 1e3);
    }
  }
  return with_truth;
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace

core::Status evaluate_stereo(const StereoEvaluationOptions& options, std::vector<MethodResult>* results) {
  if (options.pairs < 1) return core::Status::error("--pairs must be at least 1");
  std::unique_ptr<sim::World> world;
  if (core::Status s = load_world(options.scenario_file, &world); !s) return s;
  stereo::StereoCalibration calibration;
  if (core::Status s = calibration_for(options, *world, &calibration); !s) return s;
  std::vector<stereo::StereoReconstructor> reconstructors(options.methods.size());
  for (std::size_t m = 0; m < options.methods.size(); ++m) {
    stereo::ReconstructionOptions reconstruction;
    if (core::Status s = matcher_options(options.methods[m], options, &reconstruction); !s) return s;
    if (core::Status s = reconstructors[m].init(calibration, reconstruction); !s) return s;
  }
  std::vector<std::vector<double>> errors(options.methods.size()), times(options.methods.size());
  int pixels_with_truth = 0;
  auto log = core::logger("evaluate");
  for (int pair = 0; pair < options.pairs; ++pair) {
    const sim::StereoFrame frame = world->render_tissue_stereo();
    for (std::size_t m = 0; m < options.methods.size(); ++m) {
      stereo::Reconstruction rec;
      if (core::Status s = reconstructors[m].reconstruct(frame.left_bgr, frame.right_bgr, false, &rec); !s) return s;
      times[m].push_back(rec.match_ms);
      const int with_truth = collect_errors(rec, reconstructors[m], calibration.left.R.t(), world->camera().left,
                                            frame.left_depth_m, &errors[m]);
      if (m == 0) pixels_with_truth += with_truth;
    }
    log->info("pair {}/{} reconstructed by every method", pair + 1, options.pairs);
  }
  results->clear();
  for (std::size_t m = 0; m < options.methods.size(); ++m) {
    results->push_back({options.methods[m], stereo::depth_error_stats(errors[m], pixels_with_truth), median(times[m])});
    results->back().depth.density = static_cast<double>(errors[m].size()) / std::max(1, pixels_with_truth);
  }
  return core::Status::ok();
}

nlohmann::json stereo_results_json(const StereoEvaluationOptions& options,
                                   const std::vector<MethodResult>& results) {
  nlohmann::json out;
  out["scenario"] = options.scenario_file;
  out["calibration"] = options.calibration_file.empty() ? "simulator camera_info (exact)" : options.calibration_file;
  out["pairs"] = options.pairs;
  out["disparity_range_px"] = {options.disp_min, options.disp_max};
  out["threads"] = options.threads;
  for (const MethodResult& r : results) {
    out["methods"][r.method] = {{"mae_mm", r.depth.mae_mm},       {"mae_std_mm", r.depth.mae_std_mm},
                                {"rms_mm", r.depth.rms_mm},       {"bias_mm", r.depth.bias_mm},
                                {"median_abs_mm", r.depth.median_abs_mm}, {"density", r.depth.density},
                                {"points", r.depth.pixels_compared}, {"ms_per_pair", r.ms_per_pair}};
  }
  out["paper"] = {{"elas_mae_mm", 0.89}, {"elas_mae_std_mm", 0.70},
                  {"source", "Table I, in-vivo cardiac data (ELAS)"}};
  return out;
}

}  // namespace endoscan::cli
