// Benchmarks of the simulated endomicroscope's hot paths: one 300x300 frame per texture kind
// (still and moving), the texture alone, the point-query alternative, framing and decoding.
// Run: endoscan_bench_pcle --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "endoscan/sim/fibre_bundle.hpp"
#include "endoscan/sim/frame_protocol.hpp"
#include "endoscan/sim/micro_texture.hpp"
#include "endoscan/sim/pcle_renderer.hpp"
#include "endoscan/sim/surface.hpp"

#include <benchmark/benchmark.h>

namespace endoscan::sim {
namespace {

Pose tip_over(double x_um, double y_um, double gap_um) {
  Pose T = Pose::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = Vec3(x_um, y_um, gap_um) * 1e-6;
  return T;
}

MicroTexture texture_of(int kind) {
  MicroTextureConfig config;
  config.kind = static_cast<TextureKind>(kind);
  return MicroTexture(config);
}

Surface kidney() { return Surface(SurfaceConfig{}, Pose::Identity()); }

/// Arg 0: texture kind (0 fibrous, 1 cellular, 2 grid); arg 1: tip speed in mm/s along x_T.
void BM_RenderFrame(benchmark::State& state) {
  const Surface surface = kidney();
  PcleRenderer renderer({}, surface, texture_of(static_cast<int>(state.range(0))));
  const Vec3 velocity(static_cast<double>(state.range(1)) * 1e-3, 0, 0);
  cv::Mat frame;
  std::uint64_t index = 0;
  for ([[maybe_unused]] auto _ : state) {
    // Walk across the tissue so every frame gathers fresh features.
    const double x_um = -2000.0 + 0.25 * static_cast<double>(index % 16000);
    Pose T = tip_over(x_um, 500.0, 0.0);
    T.translation().z() = surface.height(T.translation().x(), T.translation().y());
    renderer.render(T, velocity, index++, frame);
    benchmark::DoNotOptimize(frame.data);
  }
  state.SetLabel(to_string(static_cast<TextureKind>(state.range(0))) + (state.range(1) ? " moving" : " still"));
}
BENCHMARK(BM_RenderFrame)->Args({0, 0})->Args({1, 0})->Args({2, 0})->Args({0, 4})->Args({1, 4})->Unit(benchmark::kMillisecond);

void BM_TextureRender300(benchmark::State& state) {
  const MicroTexture texture = texture_of(static_cast<int>(state.range(0)));
  PixelToTissue map;
  map.d_col_um = {0.8, 0.0};
  map.d_row_um = {0.0, 0.8};
  cv::Mat out;
  double x = 0.0;
  for ([[maybe_unused]] auto _ : state) {
    map.origin_um = {x += 7.0, 0.0};
    texture.render(map, {300, 300}, out);
    benchmark::DoNotOptimize(out.data);
  }
  state.SetLabel(to_string(static_cast<TextureKind>(state.range(0))));
}
BENCHMARK(BM_TextureRender300)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

/// The obvious alternative to render(): value() at every pixel (per-pixel feature lookup).
void BM_TexturePointQueries300(benchmark::State& state) {
  const MicroTexture texture = texture_of(static_cast<int>(state.range(0)));
  for ([[maybe_unused]] auto _ : state) {
    double sum = 0.0;
    for (int r = 0; r < 300; ++r) {
      for (int c = 0; c < 300; ++c) sum += texture.value(0.8 * c, 0.8 * r);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetLabel(to_string(static_cast<TextureKind>(state.range(0))));
}
BENCHMARK(BM_TexturePointQueries300)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

void BM_BuildFibreBundle(benchmark::State& state) {
  for ([[maybe_unused]] auto _ : state) {
    FibreBundle bundle;
    benchmark::DoNotOptimize(bundle.core_count());
  }
}
BENCHMARK(BM_BuildFibreBundle)->Unit(benchmark::kMillisecond);

void BM_EncodeFrame(benchmark::State& state) {
  const cv::Mat image(300, 300, CV_8UC1, cv::Scalar(77));
  std::uint64_t sequence = 0;
  for ([[maybe_unused]] auto _ : state) {
    auto bytes = encode_frame(image, sequence++, 0);
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                         (std::int64_t{300} * 300 + static_cast<std::int64_t>(kFrameHeaderBytes)));
}
BENCHMARK(BM_EncodeFrame)->Unit(benchmark::kMicrosecond);

/// Decoding a stream fed in 64 KiB chunks, as a TCP client receives it.
void BM_DecodeStream(benchmark::State& state) {
  std::vector<std::uint8_t> stream;
  const cv::Mat image(300, 300, CV_8UC1, cv::Scalar(80));  // 'P': worst case for the truncation scan
  for (int i = 0; i < 16; ++i) {
    const auto frame = encode_frame(image, static_cast<std::uint64_t>(i), 0);
    stream.insert(stream.end(), frame.begin(), frame.end());
  }
  for ([[maybe_unused]] auto _ : state) {
    FrameDecoder decoder;
    for (std::size_t i = 0; i < stream.size(); i += 65536) decoder.feed(stream.data() + i, std::min<std::size_t>(65536, stream.size() - i));
    while (auto item = decoder.pop()) benchmark::DoNotOptimize(item);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(stream.size()));
}
BENCHMARK(BM_DecodeStream)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace endoscan::sim

BENCHMARK_MAIN();
