// pCLE mosaicking cost per 300x300 frame on one core: each step (core removal, registration,
// blending), the whole Mosaicker, and a naive PyFibreBundle-like alternative (integer-pixel
// matchTemplate of the raw frame's central half against the previous full frame).
#include <endoscan/pcle/mosaicker.hpp>
#include <endoscan/sim/fibre_bundle.hpp>

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace {

using endoscan::pcle::CoreRemover;
using endoscan::pcle::FrameRegistrar;
using endoscan::pcle::MosaicCanvas;
using endoscan::pcle::Mosaicker;
using endoscan::pcle::PreparedFrame;

/// 240 frames along a circle (3 px steps) through the real tissue-paper image (its cores
/// flat-fielded away), times the simulator's honeycomb, noise sigma 4.
const std::vector<cv::Mat>& frames() {
  static const std::vector<cv::Mat> seq = [] {
    const std::string dir = std::string(ENDOSCAN_SHARED_DIR) + "/data/fibre-bundle/";
    cv::Mat paper = cv::imread(dir + "tissue_paper.tif", cv::IMREAD_GRAYSCALE);
    cv::Mat back = cv::imread(dir + "tissue_paper_back.tif", cv::IMREAD_GRAYSCALE);
    std::vector<cv::Mat> out;
    cv::Mat texture(960, 1280, CV_32F, cv::Scalar(1.0));
    if (!paper.empty() && !back.empty()) {
      paper.convertTo(paper, CV_32F);
      back.convertTo(back, CV_32F);
      cv::divide(paper, cv::max(back, 1.0), texture);
      cv::GaussianBlur(texture, texture, cv::Size(), 1.5);
      texture /= cv::mean(texture)[0];
    }
    const endoscan::sim::FibreBundle bundle;
    for (int i = 0; i < 240; ++i) {
      const double a = i * 3.0 / 150.0;
      const cv::Matx23d m(1, 0, 640 + 150 * std::cos(a) - 149.5, 0, 1, 480 + 150 * std::sin(a) - 149.5);
      cv::Mat f;
      cv::warpAffine(texture, f, m, cv::Size(300, 300), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP);
      f = f.mul(bundle.response(), 120.0);
      cv::Mat noise(f.size(), CV_32F);
      cv::randn(noise, 6.0, 4.0);
      f += noise;
      cv::Mat f8;
      f.convertTo(f8, CV_8U);
      out.push_back(f8);
    }
    return out;
  }();
  return seq;
}

void BM_MosaickerFullFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto& seq = frames();
  Mosaicker mosaicker;
  std::size_t i = 0;
  while (state.KeepRunning()) {
    if (i == seq.size()) {
      state.PauseTiming();
      mosaicker.reset();
      i = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(mosaicker.process(seq[i], static_cast<std::int64_t>(i)));
    ++i;
  }
}
BENCHMARK(BM_MosaickerFullFrame)->Unit(benchmark::kMicrosecond)->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_CoreRemoval(benchmark::State& state) {
  cv::setNumThreads(1);
  CoreRemover core;
  cv::Mat out;
  std::size_t i = 0;
  while (state.KeepRunning()) {
    benchmark::DoNotOptimize(core.apply(frames()[i++ % frames().size()], out, true).is_ok());
  }
}
BENCHMARK(BM_CoreRemoval)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

/// Two core-removed frames 10 frames (~30 px) apart on the circle; the second lies about (-3, 29.8) px from the first.
struct FramePair {
  cv::Mat a;
  cv::Mat b;
};
const FramePair& frame_pair() {
  static const FramePair pair = [] {
    CoreRemover core;
    FramePair p;
    (void)core.apply(frames()[0], p.a, false);
    (void)core.apply(frames()[10], p.b, false);
    return p;
  }();
  return pair;
}

void BM_PrepareFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  FrameRegistrar reg;
  PreparedFrame cur;
  while (state.KeepRunning()) {
    reg.prepare(frame_pair().b, cur);
    benchmark::DoNotOptimize(cur.half.data);
  }
}
BENCHMARK(BM_PrepareFrame)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

/// search_px 0: while tracking (fine search, following its peak); -1: the +-24 px coarse
/// search of a first frame or a fallback.
void BM_Registration(benchmark::State& state) {
  cv::setNumThreads(1);
  FrameRegistrar reg;
  PreparedFrame ref;
  PreparedFrame cur;
  reg.prepare(frame_pair().a, ref);
  reg.prepare(frame_pair().b, cur);
  const int search_px = static_cast<int>(state.range(0));
  while (state.KeepRunning()) {
    benchmark::DoNotOptimize(reg.match(cur, ref, {-3.0, 29.8}, search_px));
  }
}
BENCHMARK(BM_Registration)->Arg(0)->Arg(-1)->Unit(benchmark::kMicrosecond)->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_Blend(benchmark::State& state) {
  cv::setNumThreads(1);
  MosaicCanvas canvas;
  cv::Mat f;
  frames()[0].convertTo(f, CV_32F);
  int i = 0;
  while (state.KeepRunning()) {
    benchmark::DoNotOptimize(canvas.add(f, {0.37 * (i % 100), 0.21 * (i % 100)}));
    ++i;
  }
}
BENCHMARK(BM_Blend)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

/// A canvas the size of a 2 mm raster's (about 3000 x 3000 px at 0.8 um/px, grown to ~4600 px).
MosaicCanvas& large_canvas() {
  static MosaicCanvas canvas = [] {
    MosaicCanvas c;
    cv::Mat f;
    frames()[0].convertTo(f, CV_32F);
    for (int row = 0; row < 20; ++row) {
      for (int col = 0; col < 20; ++col) c.add(f, {150.0 * col, 150.0 * row});
    }
    return c;
  }();
  return canvas;
}

// /mosaic/image per tick (5 Hz, 16 new frames at 80 Hz): arg 0 the whole canvas averaged and
// reduced afresh (image() + INTER_AREA, as before), arg 1 the kept preview, updated where the
// 16 frames landed.
void BM_MosaicImageTick(benchmark::State& state) {
  cv::setNumThreads(1);
  MosaicCanvas& canvas = large_canvas();
  cv::Mat f;
  frames()[0].convertTo(f, CV_32F);
  constexpr int kMaxPx = 2048;
  int factor = 0;
  canvas.preview(kMaxPx, &factor);
  int i = 0;
  while (state.KeepRunning()) {
    for (int k = 0; k < 16; ++k, ++i) canvas.add(f, {1000.0 + 2.0 * (i % 500), 1400.0});
    if (state.range(0) == 1) {
      benchmark::DoNotOptimize(canvas.preview(kMaxPx, &factor).data);
      continue;
    }
    const cv::Mat full = canvas.image();
    cv::Mat out;
    cv::resize(full(cv::Rect(0, 0, full.cols / factor * factor, full.rows / factor * factor)), out,
               cv::Size(full.cols / factor, full.rows / factor), 0.0, 0.0, cv::INTER_AREA);
    benchmark::DoNotOptimize(out.data);
  }
  state.counters["canvas_mpx"] = 1e-6 * canvas.size().area();
}
BENCHMARK(BM_MosaicImageTick)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ReportAggregatesOnly(true);

// PyFibreBundle-like: no core removal, integer peak, central half template vs full frame.
void BM_NaiveMatchTemplate(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto& seq = frames();
  std::size_t i = 1;
  cv::Mat score;
  while (state.KeepRunning()) {
    const cv::Mat& prev = seq[(i - 1) % seq.size()];
    const cv::Mat& cur = seq[i % seq.size()];
    cv::matchTemplate(prev, cur(cv::Rect(75, 75, 150, 150)), score, cv::TM_CCOEFF_NORMED);
    cv::Point peak;
    cv::minMaxLoc(score, nullptr, nullptr, nullptr, &peak);
    benchmark::DoNotOptimize(peak);
    ++i;
  }
}
BENCHMARK(BM_NaiveMatchTemplate)->Unit(benchmark::kMicrosecond)->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
