// Stereo matching speed: ELAS (both disparity maps, LR-checked, post-processed as the preset
// says) against OpenCV SGBM (block 5, left map), on
// - sim: the simulator's default tissue, rectified, 720x576, disparities 0..127;
// - aloe: Middlebury Aloe from OpenCV's sample data, 1282x1110, disparities 0..255;
// with 1 and 2 threads (ELAS: row bands; SGBM: cv::setNumThreads for the call). Time is wall
// time, CPU is the whole process's (all threads).
//
//   endoscan_bench_stereo_matching --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "endoscan/sim/camera_model.hpp"
#include "endoscan/sim/instrument.hpp"
#include "endoscan/sim/macro_texture.hpp"
#include "endoscan/sim/marker.hpp"
#include "endoscan/sim/stereo_renderer.hpp"
#include "endoscan/sim/surface.hpp"
#include "endoscan/stereo/disparity_matcher.hpp"
#include "endoscan/stereo/elas.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#ifndef ENDOSCAN_SOURCE_DIR
#define ENDOSCAN_SOURCE_DIR "."
#endif
#ifndef ENDOSCAN_OPENCV_DATA_DIR
#define ENDOSCAN_OPENCV_DATA_DIR "/usr/share/doc/opencv-doc/examples/data"
#endif

namespace {
using namespace endoscan;

struct Pair {
  cv::Mat left, right;
  int disp_max = 0;
};

cv::Mat rectify(const sim::CameraInfo& info, const cv::Mat& raw) {
  const cv::Mat k(3, 3, CV_64F, const_cast<double*>(info.k.data()));
  const cv::Mat d(1, 5, CV_64F, const_cast<double*>(info.d.data()));
  const cv::Mat r(3, 3, CV_64F, const_cast<double*>(info.r.data()));
  const cv::Mat p(3, 4, CV_64F, const_cast<double*>(info.p.data()));
  cv::Mat map_x, map_y, out, gray;
  cv::initUndistortRectifyMap(k, d, r, p.colRange(0, 3), raw.size(), CV_32FC1, map_x, map_y);
  cv::remap(raw, out, map_x, map_y, cv::INTER_LINEAR);
  cv::cvtColor(out, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

/// The default scene of the simulator's tests: tissue 68 mm ahead, tilted 26 degrees.
const Pair& sim_pair() {
  static const Pair pair = [] {
    sim::Pose pose = sim::Pose::Identity();
    pose.linear() = sim::rotation_aiming_z(sim::Vec3(0.0, std::sin(0.45), -std::cos(0.45)));
    pose.translation() = sim::Vec3(0.0, 0.0, 0.068);
    const sim::StereoCamera camera = sim::make_stereo_camera();
    sim::StereoRenderer renderer(
        sim::StereoRendererConfig{}, camera, sim::Surface(sim::SurfaceConfig{}, pose),
        sim::MacroTexture(sim::MacroTextureConfig{}),
        sim::Instrument(sim::InstrumentConfig{},
                        sim::Marker::load(ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml")));
    const sim::StereoFrame frame = renderer.render_tissue_only();
    return Pair{rectify(camera.left_info, frame.left_bgr),
                rectify(camera.right_info, frame.right_bgr), 127};
  }();
  return pair;
}

const Pair& aloe_pair() {
  static const Pair pair = [] {
    const std::string dir = ENDOSCAN_OPENCV_DATA_DIR;
    Pair p{cv::imread(dir + "/aloeL.jpg", cv::IMREAD_GRAYSCALE),
           cv::imread(dir + "/aloeR.jpg", cv::IMREAD_GRAYSCALE), 255};
    if (p.left.empty() || p.right.empty()) {
      std::fprintf(stderr, "Aloe images missing under %s (install opencv-doc)\n", dir.c_str());
      std::exit(1);
    }
    return p;
  }();
  return pair;
}

void finish(benchmark::State& state) {
  state.counters["pairs_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Elas(benchmark::State& state, const Pair& (*data)(), const char* preset) {
  const Pair& pair = data();
  stereo::ElasParameters parameters = std::string(preset) == "middlebury"
                                          ? stereo::ElasParameters::middlebury()
                                          : stereo::ElasParameters::robotics();
  parameters.disp_max = pair.disp_max;
  stereo::Elas elas(parameters, static_cast<int>(state.range(0)));
  cv::Mat left, right;
  while (state.KeepRunning()) {
    if (!elas.compute_both(pair.left, pair.right, left, right)) {
      state.SkipWithError("ELAS failed");
      break;
    }
    benchmark::DoNotOptimize(left.data);
  }
  finish(state);
}

void BM_Sgbm(benchmark::State& state, const Pair& (*data)()) {
  const Pair& pair = data();
  stereo::MatcherOptions options;
  options.method = stereo::MatcherMethod::kSgbm;
  options.disp_max = pair.disp_max;
  options.sgbm_block_size = 5;
  options.threads = static_cast<int>(state.range(0));
  std::unique_ptr<stereo::DisparityMatcher> matcher;
  if (!stereo::make_matcher(options, &matcher)) {
    state.SkipWithError("bad SGBM options");
    return;
  }
  cv::Mat left;
  while (state.KeepRunning()) {
    if (!matcher->compute(pair.left, pair.right, left)) {
      state.SkipWithError("SGBM failed");
      break;
    }
    benchmark::DoNotOptimize(left.data);
  }
  finish(state);
}

BENCHMARK_CAPTURE(BM_Elas, sim_robotics, sim_pair, "robotics")
    ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Elas, sim_middlebury, sim_pair, "middlebury")
    ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Sgbm, sim_block5, sim_pair)
    ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Elas, aloe_robotics, aloe_pair, "robotics")
    ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Elas, aloe_middlebury, aloe_pair, "middlebury")
    ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Sgbm, aloe_block5, aloe_pair)
    ->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
