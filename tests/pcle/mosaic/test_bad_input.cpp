// Bad input and recovery: wrong type or size, dark frames, a sudden jump; the canvas and
// the position survive all of them.
#include <endoscan/pcle/mosaicker.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <optional>

namespace endoscan::pcle {
namespace {

constexpr double kWeakMatchNoiseDn = 40.0;

/// A smooth random texture (blurred noise) large enough for short paths.
cv::Mat texture() {
  static const cv::Mat tex = [] {
    cv::Mat t(1000, 1000, CV_32F);
    cv::theRNG().state = 42;
    cv::randn(t, 0.0, 1.0);
    cv::GaussianBlur(t, t, cv::Size(), 3.0);
    cv::normalize(t, t, 40.0, 200.0, cv::NORM_MINMAX);
    return t;
  }();
  return tex;
}

cv::Mat frame_at(cv::Point2d centre) {
  const cv::Matx23d m(1, 0, centre.x - 149.5, 0, 1, centre.y - 149.5);
  cv::Mat f;
  cv::warpAffine(texture(), f, m, cv::Size(300, 300), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP);
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

/// frame_at() with strong noise: it still registers, with a weak NCC peak.
cv::Mat noisy_frame_at(cv::Point2d centre, int seed) {
  const cv::Mat f = frame_at(centre);
  cv::Mat noise(f.size(), CV_8SC1);
  cv::theRNG().state = static_cast<std::uint64_t>(seed);
  cv::randn(noise, 0.0, kWeakMatchNoiseDn);
  cv::Mat out;
  cv::add(f, noise, out, cv::noArray(), CV_8U);
  return out;
}

TEST(MosaickerBadInput, WrongTypeSizeAndEmptyAreRejected) {
  Mosaicker m;
  ASSERT_TRUE(m.process(frame_at({500, 500}), 0).valid);
  const MosaicStep empty = m.process(cv::Mat(), 1);
  EXPECT_FALSE(empty.valid);
  EXPECT_EQ(empty.status, MosaicStatus::kBadInput);
  EXPECT_FALSE(empty.message.empty());
  const MosaicStep colour = m.process(cv::Mat(300, 300, CV_8UC3, cv::Scalar::all(90)), 2);
  EXPECT_EQ(colour.status, MosaicStatus::kBadInput);
  EXPECT_NE(colour.message.find("CV_8UC1"), std::string::npos);
  const MosaicStep small = m.process(cv::Mat(200, 300, CV_8UC1, cv::Scalar(90)), 3);
  EXPECT_EQ(small.status, MosaicStatus::kBadInput);
  EXPECT_NE(small.message.find("300x300"), std::string::npos);
  const MosaicStep wide = m.process(cv::Mat(300, 300, CV_16UC1, cv::Scalar(90)), 4);
  EXPECT_EQ(wide.status, MosaicStatus::kBadInput);
  EXPECT_EQ(m.canvas().frame_count(), 1);
  // And the stream continues.
  const MosaicStep next = m.process(frame_at({503, 501}), 5);
  EXPECT_TRUE(next.valid);
  EXPECT_NEAR(next.x_px, 3.0, 0.1);
  EXPECT_NEAR(next.y_px, 1.0, 0.1);
}

TEST(MosaickerBadInput, DarkFramesHoldPositionAndKeepTheMosaic) {
  Mosaicker m;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(m.process(frame_at({400.0 + 2.5 * i, 400.0}), i).valid);
  }
  const cv::Mat before = m.canvas_image();
  for (int i = 10; i < 15; ++i) {
    const MosaicStep dark = m.process(cv::Mat::zeros(300, 300, CV_8UC1), i);
    EXPECT_FALSE(dark.valid);
    EXPECT_EQ(dark.status, MosaicStatus::kDark);
    EXPECT_NEAR(dark.x_px, 22.5, 0.2);
  }
  const cv::Mat after = m.canvas_image();
  ASSERT_EQ(before.size(), after.size());
  EXPECT_EQ(cv::countNonZero(before != after), 0);
  // Back in contact 15 px further on (the probe moved while lifted): found again.
  const MosaicStep back = m.process(frame_at({437.5, 405.0}), 15);
  EXPECT_TRUE(back.valid) << back.message;
  EXPECT_NEAR(back.x_px, 37.5, 0.2);
  EXPECT_NEAR(back.y_px, 5.0, 0.2);
}

// Out of contact the probe moves on, here 90 px down and back along the row: more than the
// lost search reaches. An outside estimate 12 px off lets the frame be found against the
// frames it overlaps; where nothing was imaged before, the frame is placed at the estimate.
TEST(MosaickerBadInput, AnOutsideEstimateBridgesAGapLongerThanTheSearch) {
  Mosaicker m;
  const cv::Point2d first(250, 200);
  for (int i = 0; i <= 100; ++i) ASSERT_TRUE(m.process(frame_at(first + cv::Point2d(3 * i, 0)), i).valid);
  for (int i = 0; i < 20; ++i) EXPECT_FALSE(m.process(cv::Mat::zeros(300, 300, CV_8UC1), 200 + i).valid);
  const cv::Point2d resumed(430, 290);  // 90 px below the row, half way back along it
  ASSERT_TRUE(m.lost());
  m.predict_lost_position(resumed - first + cv::Point2d(8, -9));
  const MosaicStep found = m.process(frame_at(resumed), 300);
  ASSERT_TRUE(found.valid) << found.message;
  EXPECT_NE(found.status, MosaicStatus::kPlaced);
  EXPECT_NEAR(found.x_px, resumed.x - first.x, 0.3);
  EXPECT_NEAR(found.y_px, resumed.y - first.y, 0.3);
  EXPECT_FALSE(m.lost());
  // Gone to where nothing was imaged: placed at the estimate, then tracked from there.
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(m.process(cv::Mat::zeros(300, 300, CV_8UC1), 400 + i).valid);
  const cv::Point2d far(700, 800);
  m.predict_lost_position(far - first + cv::Point2d(5, 4));
  const MosaicStep placed = m.process(frame_at(far), 500);
  ASSERT_TRUE(placed.valid);
  EXPECT_EQ(placed.status, MosaicStatus::kPlaced);
  EXPECT_NEAR(placed.x_px, far.x - first.x + 5, 1e-9);
  const MosaicStep next = m.process(frame_at(far + cv::Point2d(3, 0)), 501);
  ASSERT_TRUE(next.valid);
  EXPECT_NEAR(next.x_px - placed.x_px, 3.0, 0.2);
}

// Without an estimate the first frame after such a gap is not found near the held position.
TEST(MosaickerBadInput, WithoutAnEstimateALongGapLeavesTheFrameUnplaced) {
  Mosaicker m;
  const cv::Point2d first(250, 200);
  for (int i = 0; i <= 100; ++i) ASSERT_TRUE(m.process(frame_at(first + cv::Point2d(3 * i, 0)), i).valid);
  EXPECT_FALSE(m.process(cv::Mat::zeros(300, 300, CV_8UC1), 200).valid);
  const MosaicStep step = m.process(frame_at({700, 800}), 300);
  EXPECT_FALSE(step.valid && std::hypot(step.x_px - 450.0, step.y_px - 600.0) < 2.0);
}

// Registration that slides along a lone edge, or locks onto the wrong period of a grid,
// is wrong with full confidence: only an outside estimate can tell. A frame registered
// beyond the estimate's gate is placed at the estimate; one within it keeps its registration.
TEST(MosaickerBadInput, AFrameFarFromTheOutsideEstimateIsPlacedThere) {
  Mosaicker m;
  const cv::Point2d first(300, 300);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(m.process(frame_at(first + cv::Point2d(2.0 * i, 0)), i).valid);
  const cv::Point2d truth = cv::Point2d(40, 0);
  m.expect_near(truth + cv::Point2d(6, -5), 20.0);
  const MosaicStep within = m.process(frame_at(first + truth), 20);
  ASSERT_TRUE(within.valid);
  EXPECT_EQ(within.status, MosaicStatus::kOk);
  EXPECT_NEAR(within.x_px, truth.x, 0.2) << "registration kept inside the gate";
  // The estimate says the probe is 60 px elsewhere (the tissue repeats there, say).
  const cv::Point2d estimate = truth + cv::Point2d(2, 60);
  m.expect_near(estimate, 20.0);
  const MosaicStep overruled = m.process(frame_at(first + truth + cv::Point2d(2, 0)), 21);
  ASSERT_TRUE(overruled.valid);
  EXPECT_EQ(overruled.status, MosaicStatus::kPlaced);
  EXPECT_NEAR(overruled.x_px, estimate.x, 1e-9);
  EXPECT_NEAR(overruled.y_px, estimate.y, 1e-9);
  EXPECT_NE(overruled.message.find("gate"), std::string::npos) << overruled.message;
  // Tracking goes on from the placed frame, and the estimate was for one frame only.
  const MosaicStep next = m.process(frame_at(first + truth + cv::Point2d(4, 0)), 22);
  ASSERT_TRUE(next.valid) << next.message;
  EXPECT_NEAR(next.x_px - overruled.x_px, 2.0, 0.3);
  EXPECT_NEAR(next.y_px - overruled.y_px, 0.0, 0.3);
}

// Registration keeps the fine motion, the outside estimate the slow part: an estimate that
// stays 10 px off the registered track draws the track to it, without changing the increments.
TEST(MosaickerBadInput, RegisteredFramesAreDrawnTowardTheOutsideEstimate) {
  for (const double pull : {0.05, 0.0}) {
    MosaickerOptions options;
    options.estimate_pull = pull;
    Mosaicker m(options);
    const cv::Point2d first(200, 300);
    MosaicStep step;
    for (int i = 0; i < 80; ++i) {
      if (i > 0) m.expect_near(cv::Point2d(2.0 * i, 10.0), 20.0);
      step = m.process(frame_at(first + cv::Point2d(2.0 * i, 0)), i);
      ASSERT_TRUE(step.valid) << step.message;
      ASSERT_NE(step.status, MosaicStatus::kPlaced);
      if (i > 1) {
        EXPECT_NEAR(step.dx_px, 2.0, 0.3) << "the increment is registration's";
      }
    }
    EXPECT_NEAR(step.x_px, 158.0, 0.5);
    EXPECT_NEAR(step.y_px, pull > 0.0 ? 10.0 : 0.0, 0.5) << "pull " << pull;
  }
}

// After a gap a weak peak is not trusted: noise that leaves an NCC between min_ncc and
// lost_min_ncc registers while tracking but not as the first frame after a dark one.
TEST(MosaickerBadInput, AWeakMatchAfterAGapIsNotTrusted) {
  for (const double lost_min_ncc : {0.5, 0.95}) {
    MosaickerOptions options;
    options.lost_min_ncc = lost_min_ncc;
    options.drift_correction = false;  // relocalisation has its own threshold
    Mosaicker m(options);
    for (int i = 0; i < 10; ++i) ASSERT_TRUE(m.process(frame_at({400.0 + 2.0 * i, 400.0}), i).valid);
    ASSERT_FALSE(m.process(cv::Mat::zeros(300, 300, CV_8UC1), 10).valid);
    const MosaicStep back = m.process(noisy_frame_at({422.0, 401.0}, 5), 11);
    if (lost_min_ncc < 0.9) {
      ASSERT_TRUE(back.valid) << back.message;
      EXPECT_LT(back.ncc, 0.95) << "the noise must leave a weak peak";
      EXPECT_NEAR(back.x_px, 22.0, 0.5);
    } else {
      EXPECT_FALSE(back.valid) << "ncc " << back.ncc;
      EXPECT_EQ(back.status, MosaicStatus::kLowConfidence);
    }
  }
}

// Frames dropped on the way (or a consumer that fell behind) leave the probe an unknown way
// on: the frame after a gap in the stamps is held to the same standard as one after a lost frame.
TEST(MosaickerBadInput, AFrameAfterAGapInTheStampsIsTreatedAsAfterALostOne) {
  MosaickerOptions options;
  options.lost_min_ncc = 0.95;
  options.drift_correction = false;
  Mosaicker m(options);
  constexpr std::int64_t kPeriodNs = 12'500'000;  // 80 Hz
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(m.process(frame_at({400.0 + 2.0 * i, 400.0}), i * kPeriodNs).valid);
  const MosaicStep next = m.process(noisy_frame_at({420.0, 400.0}, 5), 10 * kPeriodNs);
  ASSERT_TRUE(next.valid) << "the next frame in time registers as usual: " << next.message;
  const std::int64_t after_gap_ns = 11 * kPeriodNs + options.max_frame_gap_ns;
  const MosaicStep late = m.process(noisy_frame_at({422.0, 400.0}, 6), after_gap_ns);
  EXPECT_FALSE(late.valid) << "ncc " << late.ncc;
  EXPECT_TRUE(m.lost());
}

/// A lone vertical line (a grid's, between its crossings) through x = 500 of a 1000 px plane,
/// nothing else to register by.
cv::Mat line_frame_at(cv::Point2d centre) {
  static const cv::Mat plane = [] {
    cv::Mat t(1000, 1000, CV_32F);
    for (int x = 0; x < t.cols; ++x) {
      const double u = (x - 500.0) / 6.0;
      t.col(x).setTo(190.0 - 120.0 * std::exp(-0.5 * u * u));
    }
    return t;
  }();
  const cv::Matx23d m(1, 0, centre.x - 149.5, 0, 1, centre.y - 149.5);
  cv::Mat f;
  cv::warpAffine(plane, f, m, cv::Size(300, 300), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP);
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

TEST(FrameRegistrar, ALoneLineIsAnEdgeAndTissueIsNot) {
  FrameRegistrarOptions options;
  options.edge_coherence = 0.6;
  FrameRegistrar reg(options);
  CoreRemover core({CoreRemovalMethod::kGaussian});
  cv::Mat removed;
  PreparedFrame frame;
  ASSERT_TRUE(core.apply(line_frame_at({520, 500}), removed, false).is_ok());
  reg.prepare(removed, frame);
  const std::optional<cv::Point2d> along = reg.edge_direction(frame);
  ASSERT_TRUE(along);
  EXPECT_NEAR(std::abs(along->y), 1.0, 1e-3) << "the line runs along y";
  ASSERT_TRUE(core.apply(frame_at({500, 500}), removed, false).is_ok());
  reg.prepare(removed, frame);
  EXPECT_FALSE(reg.edge_direction(frame));
  EXPECT_FALSE(FrameRegistrar().edge_direction(frame)) << "off by default";
}

// Sliding along a line the frames cannot show the motion along it: registration gives the
// motion across the line, the outside estimate the motion along it (its error along a line
// does not blur the line). Without an estimate the frames would stay where they began.
TEST(MosaickerBadInput, AlongALoneLineTheOutsideEstimateGivesTheMotion) {
  MosaickerOptions options;
  options.registrar.edge_coherence = 0.6;
  options.estimate_pull = 0.0;  // the edge rule alone (the pull would draw across the line too)
  Mosaicker m(options);
  const cv::Point2d start(520, 300);
  const cv::Point2d step_px(0.5, 3.0);  // mostly along the line
  const cv::Point2d estimate_error_px(1.5, 4.0);
  MosaicStep last;
  for (int i = 0; i < 60; ++i) {
    const cv::Point2d truth = step_px * i;
    if (i > 0) m.expect_near(truth + estimate_error_px, 40.0);
    last = m.process(line_frame_at(start + truth), i);
    ASSERT_TRUE(last.valid) << "frame " << i << ": " << last.message;
    EXPECT_NE(last.status, MosaicStatus::kPlaced) << "frame " << i;
  }
  const cv::Point2d truth = step_px * 59;
  EXPECT_NEAR(last.x_px, truth.x, 0.5) << "across the line: registration's";
  EXPECT_NEAR(last.y_px, truth.y + estimate_error_px.y, 0.5) << "along the line: the estimate's";
}

// The outside estimate's source fell behind (a stalled process): the frame after a gap waits
// for it rather than registering unchecked; a frame in the middle of tracking goes on as usual.
TEST(MosaickerBadInput, WithoutTheLateEstimateAFrameAfterAGapWaits) {
  Mosaicker m;
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(m.process(frame_at({400.0 + 2.0 * i, 400.0}), i).valid);
  m.estimate_missing();
  EXPECT_TRUE(m.process(frame_at({420.0, 400.0}), 10).valid) << "not after a gap";
  ASSERT_FALSE(m.process(cv::Mat::zeros(300, 300, CV_8UC1), 11).valid);
  m.estimate_missing();
  const MosaicStep waiting = m.process(frame_at({422.0, 400.0}), 12);
  EXPECT_FALSE(waiting.valid);
  EXPECT_EQ(waiting.status, MosaicStatus::kLowConfidence);
  EXPECT_NE(waiting.message.find("outside estimate"), std::string::npos) << waiting.message;
  const MosaicStep back = m.process(frame_at({424.0, 400.0}), 13);  // for one call only
  ASSERT_TRUE(back.valid) << back.message;
  EXPECT_NEAR(back.x_px, 24.0, 0.2);
}

TEST(MosaickerBadInput, FlatFrameIsLowTexture) {
  Mosaicker m;
  const MosaicStep flat = m.process(cv::Mat(300, 300, CV_8UC1, cv::Scalar(120)), 0);
  EXPECT_FALSE(flat.valid);
  EXPECT_EQ(flat.status, MosaicStatus::kLowTexture);
  EXPECT_EQ(m.canvas().frame_count(), 0);
}

TEST(MosaickerBadInput, UnrelatedJumpIsRejectedWithoutCorruptingTheMosaic) {
  Mosaicker m;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(m.process(frame_at({300.0 + 2.0 * i, 300.0}), i).valid);
  }
  const int blended = m.canvas().frame_count();
  // Contact lost and regained 300 px away: nothing overlaps, so nothing may be blended.
  for (int i = 10; i < 13; ++i) {
    const MosaicStep lost = m.process(frame_at({650.0, 650.0}), i);
    EXPECT_FALSE(lost.valid);
    EXPECT_NEAR(lost.x_px, 18.0, 0.2);
  }
  EXPECT_EQ(m.canvas().frame_count(), blended);
  // The probe returns near where it was: tracking resumes.
  const MosaicStep back = m.process(frame_at({322.0, 303.0}), 13);
  EXPECT_TRUE(back.valid) << back.message;
  EXPECT_NEAR(back.x_px, 22.0, 0.2);
  EXPECT_NEAR(back.y_px, 3.0, 0.2);
}

TEST(MosaickerBadInput, ResetStartsANewRegion) {
  Mosaicker m;
  ASSERT_TRUE(m.process(frame_at({300, 300}), 0).valid);
  ASSERT_TRUE(m.process(frame_at({304, 300}), 1).valid);
  m.reset();
  EXPECT_EQ(m.canvas().frame_count(), 0);
  const MosaicStep first = m.process(frame_at({700, 700}), 2);
  EXPECT_EQ(first.status, MosaicStatus::kFirstFrame);
  EXPECT_DOUBLE_EQ(first.x_px, 0.0);
}

TEST(MosaicCanvas, GrowsAndKeepsTheOrigin) {
  MosaicCanvas canvas;
  cv::Mat f(300, 300, CV_32F, cv::Scalar(100.0F));
  ASSERT_TRUE(canvas.add(f, {0, 0}));
  EXPECT_EQ(canvas.size(), cv::Size(300, 300));
  ASSERT_TRUE(canvas.add(f, {-50.25, 20.5}));
  EXPECT_GT(canvas.size().width, 350);
  EXPECT_NEAR(canvas.origin_px().x, 149.5 + 51 + 256, 1e-9);
  const cv::Mat img = canvas.image();
  const cv::Point o(static_cast<int>(canvas.origin_px().x), static_cast<int>(canvas.origin_px().y));
  EXPECT_EQ(img.at<std::uint8_t>(o), 100);
  EXPECT_FALSE(canvas.add(cv::Mat(10, 10, CV_32F), {0, 0}));
  EXPECT_FALSE(canvas.add(cv::Mat(300, 300, CV_8U), {0, 0}));
}

/// The canvas image reduced the plain way: INTER_AREA over the whole blocks of image().
cv::Mat reduced_image(const MosaicCanvas& canvas, int factor) {
  const cv::Mat full = canvas.image();
  const cv::Mat blocks = full(cv::Rect(0, 0, full.cols / factor * factor, full.rows / factor * factor));
  if (factor == 1) return blocks.clone();
  cv::Mat out;
  cv::resize(blocks, out, cv::Size(blocks.cols / factor, blocks.rows / factor), 0.0, 0.0, cv::INTER_AREA);
  return out;
}

// The kept preview, updated where frames landed, equals the whole image reduced afresh: along
// a path that grows the canvas (every block moves) and then stays inside it (only the blocks
// touched are recomputed), unreduced and reduced.
TEST(MosaicCanvas, ThePreviewKeptUpToDateEqualsTheImageReducedAfresh) {
  for (const int max_px : {4096, 400}) {
    MosaicCanvas canvas;
    int factor = 0;
    EXPECT_TRUE(canvas.preview(max_px, &factor).empty());
    cv::Mat frame(300, 300, CV_32F);
    for (int i = 0; i < 40; ++i) {
      cv::randu(frame, 20.0, 220.0);
      const int row = i / 10;  // 10 frames a row
      const cv::Point2d position(37.3 * (i % 10) - 90.0, 51.7 * row + 0.4 * i);
      ASSERT_TRUE(canvas.add(frame, position));
      if (i % 3 != 0) continue;  // several frames between two previews, as at 5 Hz
      const cv::Mat& preview = canvas.preview(max_px, &factor);
      const cv::Mat expected = reduced_image(canvas, factor);
      ASSERT_EQ(preview.size(), expected.size()) << "frame " << i;
      EXPECT_EQ(cv::countNonZero(preview != expected), 0) << "frame " << i << ", factor " << factor;
    }
    if (max_px == 400) {
      EXPECT_GE(factor, 2) << "canvas " << canvas.size();
    } else {
      EXPECT_EQ(factor, 1) << "canvas " << canvas.size();
    }
    canvas.clear();
    EXPECT_TRUE(canvas.preview(max_px, &factor).empty());
  }
}

TEST(MosaicCanvas, FeatheringBlendsInsteadOfOverwriting) {
  MosaicCanvas canvas;
  ASSERT_TRUE(canvas.add(cv::Mat(300, 300, CV_32F, cv::Scalar(50.0F)), {0, 0}));
  ASSERT_TRUE(canvas.add(cv::Mat(300, 300, CV_32F, cv::Scalar(150.0F)), {100, 0}));
  const cv::Mat img = canvas.image();
  const cv::Point o(static_cast<int>(canvas.origin_px().x), static_cast<int>(canvas.origin_px().y));
  // Halfway between the centres both weigh the same; at each centre its own frame dominates.
  EXPECT_NEAR(img.at<std::uint8_t>(o + cv::Point(50, 0)), 100, 2);
  EXPECT_LT(img.at<std::uint8_t>(o + cv::Point(0, 0)), 80);
  EXPECT_GT(img.at<std::uint8_t>(o + cv::Point(100, 0)), 120);
}

TEST(FrameRegistrar, RecoversSubPixelShiftWithoutLockingToIntegers) {
  FrameRegistrar reg;
  CoreRemover core({CoreRemovalMethod::kGaussian});
  cv::Mat a;
  cv::Mat b;
  ASSERT_TRUE(core.apply(frame_at({500, 500}), a, false).is_ok());
  PreparedFrame ref;
  reg.prepare(a, ref);
  double worst = 0.0;
  for (int step = 0; step <= 12; ++step) {
    const double s = 0.25 * step;
    ASSERT_TRUE(core.apply(frame_at({500 + s, 500 - 0.5 * s}), b, false).is_ok());
    PreparedFrame cur;
    reg.prepare(b, cur);
    const PairMatch m = reg.match(cur, ref, {0, 0});
    ASSERT_TRUE(reg.confident(m));
    worst = std::max({worst, std::abs(m.offset_px.x - s), std::abs(m.offset_px.y + 0.5 * s)});
  }
  EXPECT_LT(worst, 0.05);
}

}  // namespace
}  // namespace endoscan::pcle
