// Accuracy with known truth: 300x300 frames cut at sub-pixel positions from the real
// tissue-paper image (its own honeycomb flat-fielded away with the bundle's background
// image, then upsampled 2x to give room for the paths), times the simulator's fixed
// honeycomb, plus noise sigma 4; raster with overshoot and an Archimedean spiral.
#include <endoscan/pcle/mosaicker.hpp>
#include <endoscan/sim/fibre_bundle.hpp>
#include <pcle_sequence.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace endoscan::pcle {
namespace {

using test::FramePath;
using FrameMaker = test::PcleFrameMaker;

struct Accuracy {
  double rms_px = 0.0;
  double max_px = 0.0;
  double final_px = 0.0;
  int valid = 0;
  int frames = 0;
  int corrected = 0;
};

Accuracy run(const FramePath& path, const FrameMaker& maker, const MosaickerOptions& options,
             Mosaicker* keep = nullptr) {
  Mosaicker local(options);
  Mosaicker& mosaicker = keep != nullptr ? *keep : local;
  Accuracy acc;
  double sum_sq = 0.0;
  const cv::Point2d start = path.front();
  for (std::size_t i = 0; i < path.size(); ++i) {
    const MosaicStep step = mosaicker.process(maker.frame(path[i], static_cast<int>(i)),
                                              static_cast<std::int64_t>(i) * 12'500'000);
    ++acc.frames;
    if (!step.valid) {
      continue;
    }
    ++acc.valid;
    acc.corrected += step.loop_closure ? 1 : 0;
    const cv::Point2d truth = path[i] - start;
    const double err = std::hypot(step.x_px - truth.x, step.y_px - truth.y);
    sum_sq += err * err;
    acc.max_px = std::max(acc.max_px, err);
    acc.final_px = err;
  }
  acc.rms_px = std::sqrt(sum_sq / std::max(1, acc.valid));
  return acc;
}

void print(const char* name, const Accuracy& a) {
  std::printf("[accuracy] %-34s frames %4d valid %4d closures %4d  rms %.3f  max %.3f  final %.3f px\n",
              name, a.frames, a.valid, a.corrected, a.rms_px, a.max_px, a.final_px);
}

class MosaicAccuracy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cv::Mat texture = test::load_tissue_texture(ENDOSCAN_SHARED_DIR);
    if (texture.empty()) {
      return;
    }
    sim::FibreBundleConfig config;
    bundle_ = std::make_unique<sim::FibreBundle>(config);
    cv::Mat disc;
    bundle_->disc_mask().convertTo(disc, CV_32F, 1.0 / 255.0);
    cv::GaussianBlur(disc, disc, cv::Size(), 3.0);
    honeycomb_ = std::make_unique<FrameMaker>(texture, bundle_->response());
    plain_ = std::make_unique<FrameMaker>(texture, disc);
  }
  static void TearDownTestSuite() {
    honeycomb_.reset();
    plain_.reset();
    bundle_.reset();
  }
  void SetUp() override {
    if (!honeycomb_) {
      GTEST_SKIP() << "shared/data/fibre-bundle images not found";
    }
  }
  static std::unique_ptr<sim::FibreBundle> bundle_;
  static std::unique_ptr<FrameMaker> honeycomb_;
  static std::unique_ptr<FrameMaker> plain_;
};
std::unique_ptr<sim::FibreBundle> MosaicAccuracy::bundle_;
std::unique_ptr<FrameMaker> MosaicAccuracy::honeycomb_;
std::unique_ptr<FrameMaker> MosaicAccuracy::plain_;

TEST_F(MosaicAccuracy, SpiralWithHoneycombIsSubPixel) {
  const FramePath path = test::spiral_path();
  MosaickerOptions options;
  const Accuracy corrected = run(path, *honeycomb_, options);
  options.drift_correction = false;
  const Accuracy odometry = run(path, *honeycomb_, options);
  print("spiral, honeycomb, drift corr.", corrected);
  print("spiral, honeycomb, no drift corr.", odometry);
  EXPECT_GT(path.size(), 500U);
  EXPECT_EQ(corrected.valid, corrected.frames);
  EXPECT_GT(corrected.corrected, 0);
  // Measured (Release): rms 0.164, max 0.644, final 0.111 px; without drift correction
  // rms 0.453, max 0.950, final 0.704 px. The target: a maximum of 1 px.
  EXPECT_LE(corrected.max_px, 1.0);
  EXPECT_LE(corrected.rms_px, 0.3);
  EXPECT_LE(corrected.final_px, 0.5);
  EXPECT_LT(corrected.final_px, odometry.final_px);
  EXPECT_LE(odometry.max_px, 2.0);
}

TEST_F(MosaicAccuracy, RasterWithHoneycombIsSubPixel) {
  const FramePath path = test::raster_path();
  MosaickerOptions options;
  const Accuracy corrected = run(path, *honeycomb_, options);
  options.drift_correction = false;
  const Accuracy odometry = run(path, *honeycomb_, options);
  print("raster, honeycomb, drift corr.", corrected);
  print("raster, honeycomb, no drift corr.", odometry);
  EXPECT_GT(path.size(), 500U);
  EXPECT_EQ(corrected.valid, corrected.frames);
  EXPECT_GT(corrected.corrected, 0);
  // Measured (Release): rms 0.141, max 0.342, final 0.126 px; without drift correction
  // rms 0.227, max 0.497, final 0.109 px.
  EXPECT_LE(corrected.max_px, 1.0);
  EXPECT_LE(corrected.rms_px, 0.45);
  EXPECT_LE(corrected.final_px, 0.5);
  EXPECT_LT(corrected.rms_px, odometry.rms_px);
  EXPECT_LE(odometry.max_px, 2.0);
}

// The measurement behind CoreRemoverOptions' default: odometry alone (no drift correction)
// exposes the pull of whatever fixed pattern is left, over both paths (the raster's
// one-directional rows show it most).
TEST_F(MosaicAccuracy, CoreRemovalMethodsCompared) {
  const FramePath spiral = test::spiral_path();
  const FramePath raster = test::raster_path();
  MosaickerOptions options;
  options.drift_correction = false;
  const auto both = [&](const char* name, const FrameMaker& maker) {
    const Accuracy a = run(spiral, maker, options);
    const Accuracy b = run(raster, maker, options);
    print((std::string(name) + ", spiral").c_str(), a);
    print((std::string(name) + ", raster").c_str(), b);
    return std::hypot(a.rms_px, b.rms_px) / std::sqrt(2.0);
  };
  options.core.method = CoreRemovalMethod::kNone;
  const double none = both("no core removal", *honeycomb_);
  options.core.method = CoreRemovalMethod::kGaussian;
  const double gaussian = both("gaussian", *honeycomb_);
  options.core.method = CoreRemovalMethod::kFlatField;
  const double flat = both("flat field", *honeycomb_);
  const double no_cores = both("flat field, no cores", *plain_);
  std::printf("[accuracy] odometry rms over both paths: none %.3f gaussian %.3f flat field %.3f "
              "no cores %.3f px\n", none, gaussian, flat, no_cores);
  // Measured (Release): none 2.40, gaussian 0.73, flat field 0.36, no cores 0.35 px.
  EXPECT_LT(gaussian, 0.5 * none);
  EXPECT_LT(flat, 0.8 * gaussian);
  EXPECT_LT(flat, 0.5);
}

// The anchor's method (PyFibreBundle's Mosaic): the raw frame's central half located in the
// previous raw frame by integer-pixel NCC, shifts summed. It drifts; ours must not.
Accuracy run_naive(const FramePath& path, const FrameMaker& maker) {
  Accuracy acc;
  double sum_sq = 0.0;
  cv::Mat previous = maker.frame(path.front(), 0);
  cv::Point2d position;
  cv::Mat score;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const cv::Mat current = maker.frame(path[i], static_cast<int>(i));
    cv::matchTemplate(previous, current(cv::Rect(75, 75, 150, 150)), score, cv::TM_CCOEFF_NORMED);
    cv::Point peak;
    cv::minMaxLoc(score, nullptr, nullptr, nullptr, &peak);
    position += cv::Point2d(peak.x - 75, peak.y - 75);
    const cv::Point2d truth = path[i] - path.front();
    const double err = std::hypot(position.x - truth.x, position.y - truth.y);
    sum_sq += err * err;
    acc.max_px = std::max(acc.max_px, err);
    acc.final_px = err;
    previous = current;
    ++acc.frames;
  }
  acc.valid = acc.frames;
  acc.rms_px = std::sqrt(sum_sq / std::max(1, acc.frames));
  return acc;
}

TEST_F(MosaicAccuracy, NaiveConsecutiveRegistrationDriftsAndOursDoesNot) {
  const FramePath path = test::spiral_path();
  const Accuracy naive_plain = run_naive(path, *plain_);
  const Accuracy naive_honeycomb = run_naive(path, *honeycomb_);
  const Accuracy ours = run(path, *honeycomb_, MosaickerOptions{});
  print("spiral, naive, no cores", naive_plain);
  print("spiral, naive, honeycomb", naive_honeycomb);
  print("spiral, ours, honeycomb", ours);
  // Measured (Release): naive without cores rms 8.1, max 17.2 px (integer steps of ~3 px
  // round off); with the honeycomb it locks to zero shift (rms 177 px); ours 0.16 / 0.64 px.
  EXPECT_LT(ours.rms_px * 3.0, naive_plain.rms_px);
  EXPECT_LT(ours.max_px * 2.0, naive_honeycomb.max_px);
}

// MosaicShift's contract: dx, dy are what registration measured; loop closures move x, y
// only, and from the first one on drift_corrected says x, y are no longer the sum of dx, dy.
TEST_F(MosaicAccuracy, ClosuresMoveThePositionNotTheIncrements) {
  const FramePath path = test::raster_path();
  Mosaicker mosaicker;
  cv::Point2d summed;
  bool closed = false;
  int closures = 0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const MosaicStep step = mosaicker.process(honeycomb_->frame(path[i], static_cast<int>(i)),
                                              static_cast<std::int64_t>(i));
    ASSERT_TRUE(step.valid) << "frame " << i;
    summed += cv::Point2d(step.dx_px, step.dy_px);
    closed = closed || step.loop_closure;
    closures += step.loop_closure ? 1 : 0;
    EXPECT_EQ(step.drift_corrected, closed) << "frame " << i;
    if (!closed) {
      EXPECT_NEAR(step.x_px, summed.x, 1e-9);
      EXPECT_NEAR(step.y_px, summed.y, 1e-9);
    }
  }
  EXPECT_GT(closures, 10);
  EXPECT_GT(std::hypot(summed.x - mosaicker.position_px().x, summed.y - mosaicker.position_px().y),
            0.05);
}

// The real bundle's honeycomb: a 300x300 window of tissue_paper_back.tif (the real bundle
// with no sample), fixed to the frame, over the moving texture. Its cores and their varied
// transmission are the real ones, at the real image's spacing.
TEST_F(MosaicAccuracy, RealBundleHoneycombIsRemoved) {
  const std::string dir = std::string(ENDOSCAN_SHARED_DIR) + "/data/fibre-bundle/";
  cv::Mat back = cv::imread(dir + "tissue_paper_back.tif", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(back.empty());
  cv::Mat response;
  back(cv::Rect(back.cols / 2 - 150, back.rows / 2 - 150, 300, 300)).convertTo(response, CV_32F);
  response /= cv::mean(response)[0];
  const FrameMaker real(test::load_tissue_texture(ENDOSCAN_SHARED_DIR), response);
  const FramePath path = test::spiral_path();
  MosaickerOptions options;
  const Accuracy flat = run(path, real, options);
  options.core.method = CoreRemovalMethod::kGaussian;
  const Accuracy gaussian = run(path, real, options);
  options.core.method = CoreRemovalMethod::kNone;
  const Accuracy none = run(path, real, options);
  print("spiral, real honeycomb, flat field", flat);
  print("spiral, real honeycomb, gaussian", gaussian);
  print("spiral, real honeycomb, none", none);
  // Measured (Release): flat field rms 0.19, max 0.59 px; gaussian 0.49, 1.67 px; none
  // locks to zero shift (rms 246 px). An estimate of the dark level from the darkest 2 % of
  // pixels, which a window inside the disc does not have, made the flat field fail here.
  EXPECT_EQ(flat.valid, flat.frames);
  EXPECT_LE(flat.max_px, 1.0);
  EXPECT_LT(flat.max_px, gaussian.max_px);
  EXPECT_LT(flat.rms_px * 100.0, none.rms_px);
}

TEST_F(MosaicAccuracy, CanvasCoversThePathAndMatchesTheTexture) {
  const FramePath path = test::spiral_path();
  Mosaicker mosaicker;
  run(path, *honeycomb_, MosaickerOptions{}, &mosaicker);
  const cv::Mat image = mosaicker.canvas_image();
  ASSERT_FALSE(image.empty());
  // The spiral spans ~500 px plus a frame: the canvas must have grown beyond one frame.
  EXPECT_GT(image.cols, 700);
  EXPECT_GT(image.rows, 700);
  const cv::Point2d origin = mosaicker.canvas_origin_px();
  EXPECT_GT(origin.x, 300.0);
  EXPECT_GT(origin.y, 300.0);
  EXPECT_DOUBLE_EQ(mosaicker.um_per_px(), 0.8);
  // A patch of the mosaic around the start correlates with the texture there.
  const cv::Rect patch(static_cast<int>(origin.x) - 65, static_cast<int>(origin.y) - 65, 130, 130);
  cv::Mat expected = honeycomb_->frame(path.front(), 0);
  cv::Mat score;
  cv::matchTemplate(image(patch), expected(cv::Rect(100, 100, 100, 100)), score,
                    cv::TM_CCOEFF_NORMED);
  double best = 0.0;
  cv::minMaxLoc(score, nullptr, &best);
  EXPECT_GT(best, 0.8);
}

}  // namespace
}  // namespace endoscan::pcle
