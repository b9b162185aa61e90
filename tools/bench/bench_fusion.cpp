// 3-D fusion cost per mosaic update on one core: a region's 2048 px /mosaic/image laid onto a
// 0.2 mm surface (the kidney phantom) from scratch, the same after the canvas grew by 64 px
// (what the component pays at 5 Hz while the mosaic grows: only the new lattice nodes are
// searched), each with pixels interpolated on a 25 um lattice and, as the alternative, with a
// surface search for every pixel (lattice 1 um, under the 1.6 um pixel).
#include "endoscan/fusion/mosaic_fusion.hpp"
#include "endoscan/sim/surface.hpp"

#include <benchmark/benchmark.h>

#include <vector>

namespace {

using endoscan::fusion::FusionOptions;
using endoscan::fusion::FusionUpdate;
using endoscan::fusion::MosaicFusion;
using endoscan::fusion::MosaicView;

const endoscan::sim::Surface& phantom() {
  static const endoscan::sim::Surface surface = [] {
    endoscan::sim::SurfaceConfig config;
    config.seed = 1;
    return endoscan::sim::Surface(config, endoscan::sim::Pose::Identity());
  }();
  return surface;
}

std::vector<endoscan::fusion::SurfaceSample> surface_samples() {
  const endoscan::sim::Surface& surface = phantom();
  std::vector<endoscan::fusion::SurfaceSample> samples;
  for (int i = -25; i <= 25; ++i) {    // 0.2 mm apart over 10 mm
    for (int j = -25; j <= 25; ++j) {
      const double x = 0.2e-3 * i;
      const double y = 0.2e-3 * j;
      endoscan::fusion::SurfaceSample s;
      s.point = Eigen::Vector3d(x, y, surface.height(x, y)).cast<float>();
      s.normal = surface.normal(x, y).cast<float>();
      samples.push_back(s);
    }
  }
  return samples;
}

/// A 3.3 mm region at 1.6 um a pixel (the mosaicker's 2048 px preview), `grown_px` more each
/// side, every pixel imaged.
MosaicView region(int grown_px) {
  MosaicView view;
  view.region_id = "r";
  view.image = cv::Mat(2048 + grown_px, 2048 + grown_px, CV_8UC1, cv::Scalar(120));
  view.um_per_px = 1.6;
  view.origin_px = cv::Point2d(1023.5 + grown_px, 1023.5 + grown_px);
  view.T_camera_image.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();  // z_I into the tissue
  view.T_camera_image.translation() = Eigen::Vector3d(0.0, 0.0, phantom().height(0.0, 0.0));
  view.origin_known = true;
  return view;
}

/// range(0): the point budget; range(1): the lattice in um (1: a surface search per pixel, the
/// alternative).
MosaicFusion configured(const benchmark::State& state) {
  MosaicFusion fusion;
  FusionOptions options;
  options.max_points_per_region = static_cast<std::size_t>(state.range(0));
  options.lattice_um = static_cast<double>(state.range(1));
  if (!fusion.configure(options) || !fusion.set_surface(surface_samples())) std::abort();
  return fusion;
}

void BM_FuseRegionFromScratch(benchmark::State& state) {
  const MosaicView view = region(0);
  while (state.KeepRunning()) {
    MosaicFusion fusion = configured(state);
    FusionUpdate update;
    if (!fusion.update(view, &update)) std::abort();
    state.counters["points"] = static_cast<double>(update.points);
  }
}
BENCHMARK(BM_FuseRegionFromScratch)->Args({250000, 25})->Args({5000000, 25})->Args({250000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FuseRegionAfterItGrew(benchmark::State& state) {
  const MosaicView before = region(0);
  const MosaicView after = region(64);
  MosaicFusion fusion = configured(state);
  FusionUpdate update;
  while (state.KeepRunning()) {
    state.PauseTiming();
    fusion.clear();
    if (!fusion.update(before, &update)) std::abort();
    state.ResumeTiming();
    if (!fusion.update(after, &update)) std::abort();
    state.counters["projected"] = static_cast<double>(update.projected);
  }
}
BENCHMARK(BM_FuseRegionAfterItGrew)->Args({250000, 25})->Args({5000000, 25})->Args({250000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
