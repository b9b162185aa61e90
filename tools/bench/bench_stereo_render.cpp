// Cost of one simulated stereo pair (720x576 bgr8 left + right, left depth, dot truth) on one
// core, against the 40 ms a 25 Hz camera allows:
// - cached: the static tissue layer is rendered once, each frame composites the instrument
//   (the simulator's mode);
// - uncached: the obvious alternative, re-rasterising the tissue every frame;
// - motion blur: cached, with the instrument drawn at 5 sub-poses over the exposure.
// OpenCV is pinned to one thread so the figure is per core (cv::remap and GaussianBlur would
// otherwise use both cores of this machine).
//
//   endoscan_bench_stereo_render --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "endoscan/sim/stereo_renderer.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <memory>

#ifndef ENDOSCAN_SOURCE_DIR
#define ENDOSCAN_SOURCE_DIR "."  // run from the source tree when the build does not say
#endif

namespace {
using namespace endoscan::sim;

/// The default scene: tissue 68 mm ahead, tilted 26 degrees; the probe upright in front of it.
struct Scene {
  Surface surface{SurfaceConfig{}, tissue_pose()};
  MacroTexture texture{MacroTextureConfig{}};
  Instrument instrument{InstrumentConfig{},
                        Marker::load(ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml")};
  StereoCamera camera = make_stereo_camera();

  static Pose tissue_pose() {
    Pose pose = Pose::Identity();
    pose.linear() = rotation_aiming_z(Vec3(0.0, std::sin(0.45), -std::cos(0.45)));
    pose.translation() = Vec3(0.0, 0.0, 0.068);
    return pose;
  }
  std::unique_ptr<StereoRenderer> renderer(bool cached) const {
    StereoRendererConfig config;
    config.cache_background = cached;
    return std::make_unique<StereoRenderer>(config, camera, surface, texture, instrument);
  }
};

const Scene& scene() {
  static const Scene instance;
  return instance;
}

/// The probe upright (z_D down the image, marker facing the camera), swaying by frame.
Pose tip_pose(int frame) {
  Eigen::Matrix3d upright;
  upright.col(0) = -Vec3::UnitX();
  upright.col(1) = Vec3::UnitZ();
  upright.col(2) = Vec3::UnitY();
  const double phase = 0.1 * frame;
  Pose pose = Pose::Identity();
  pose.linear() = Eigen::AngleAxisd(0.5 + 0.1 * std::sin(phase), Vec3::UnitX()) * upright;
  pose.translation() = Vec3(0.004 + 0.003 * std::sin(phase), 0.012, 0.055);
  return pose;
}

void run(benchmark::State& state, bool cached, bool blur) {
  cv::setNumThreads(1);
  const auto renderer = scene().renderer(cached);
  int frame = 0;
  while (state.KeepRunning()) {
    const Pose pose = tip_pose(frame++);
    StereoFrame out = blur ? renderer->render(pose, tip_pose(frame - 2)) : renderer->render(pose);
    benchmark::DoNotOptimize(out.left_bgr.data);
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
}

void BM_StereoPairCached(benchmark::State& state) { run(state, true, false); }
void BM_StereoPairUncached(benchmark::State& state) { run(state, false, false); }
void BM_StereoPairCachedMotionBlur(benchmark::State& state) { run(state, true, true); }

/// The per-frame fixed cost: copying the cached layer, blur, distortion, noise, depth.
void BM_StereoPairTissueOnly(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto renderer = scene().renderer(true);
  while (state.KeepRunning()) {
    StereoFrame out = renderer->render_tissue_only();
    benchmark::DoNotOptimize(out.left_bgr.data);
  }
}

void BM_RendererConstruction(benchmark::State& state) {
  cv::setNumThreads(1);
  while (state.KeepRunning()) benchmark::DoNotOptimize(scene().renderer(true).get());
}

BENCHMARK(BM_StereoPairCached)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_StereoPairUncached)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_StereoPairCachedMotionBlur)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_StereoPairTissueOnly)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_RendererConstruction)->Unit(benchmark::kMillisecond)->Iterations(3);
}  // namespace

BENCHMARK_MAIN();
