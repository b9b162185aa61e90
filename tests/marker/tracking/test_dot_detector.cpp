// DotDetector on drawn images: anti-aliased dots (supersampled) on a white plate against a
// dark background, with noise, blur, highlights and tissue-like clutter.
#include "endoscan/marker/dot_detector.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace endoscan::marker {
namespace {

constexpr int kSuper = 8;  // supersampling of the drawings

struct Dot {
  cv::Point2d centre;
  cv::Size2d axes;  ///< full diameters along the ellipse's axes, px
  double angle_deg = 0.0;
};

/// A 400x300 grey image: dark background (20), a white plate (220) with the dots (ink at 15),
/// drawn at 8x and averaged down so edges are anti-aliased and centroids exact.
cv::Mat draw(const std::vector<Dot>& dots, const cv::Rect& plate = {60, 40, 280, 220}) {
  cv::Mat big(300 * kSuper, 400 * kSuper, CV_8UC1, cv::Scalar(20));
  cv::rectangle(big, cv::Rect(plate.x * kSuper, plate.y * kSuper, plate.width * kSuper,
                              plate.height * kSuper),
                cv::Scalar(220), cv::FILLED);
  for (const Dot& d : dots) {
    // Pixel centres: x_super = (x + 0.5) * 8 - 0.5; 4 fractional bits.
    const cv::Point centre(static_cast<int>(std::lround(((d.centre.x + 0.5) * kSuper - 0.5) * 16)),
                           static_cast<int>(std::lround(((d.centre.y + 0.5) * kSuper - 0.5) * 16)));
    const cv::Size axes(static_cast<int>(std::lround(d.axes.width * kSuper * 8)),
                        static_cast<int>(std::lround(d.axes.height * kSuper * 8)));
    cv::ellipse(big, centre, axes, d.angle_deg, 0, 360, cv::Scalar(15), cv::FILLED, cv::LINE_8, 4);
  }
  cv::Mat image;
  cv::resize(big, image, cv::Size(400, 300), 0, 0, cv::INTER_AREA);
  return image;
}

void add_noise(cv::Mat* image, double sigma, unsigned seed) {
  cv::Mat noise(image->size(), CV_32F);
  cv::theRNG().state = seed;
  cv::randn(noise, 0.0, sigma);
  cv::Mat f;
  image->convertTo(f, CV_32F);
  cv::Mat(f + noise).convertTo(*image, CV_8U);
}

std::vector<Dot> pattern() {
  return {{{110.3, 90.7}, {24, 24}, 0},   {{170.55, 95.2}, {15, 15}, 0},
          {{235.1, 88.45}, {9, 9}, 0},    {{120.8, 170.15}, {15, 9.5}, 30},
          {{200.25, 160.6}, {24, 14}, -60}, {{290.7, 200.35}, {12, 12}, 0}};
}

/// The detected blob nearest `where` (px), or nullptr.
const DotBlob* nearest(const std::vector<DotBlob>& blobs, const cv::Point2d& where, double within) {
  const DotBlob* best = nullptr;
  for (const DotBlob& b : blobs) {
    const double d = cv::norm(b.centre_px - where);
    if (d < within) {
      within = d;
      best = &b;
    }
  }
  return best;
}

TEST(DotDetector, FindsEveryDotWithAnUnbiasedCentre) {
  cv::Mat image = draw(pattern());
  add_noise(&image, 2.5, 1);
  DotDetector detector;
  std::vector<DotBlob> blobs;
  ASSERT_TRUE(detector.detect(image, &blobs));
  EXPECT_EQ(blobs.size(), pattern().size()) << "the plate's corners or edges made blobs";
  for (const Dot& dot : pattern()) {
    const DotBlob* b = nearest(blobs, dot.centre, 2.0);
    ASSERT_NE(b, nullptr) << dot.centre;
    // Noise of 2.5 grey levels moves a 9-24 px dot's centroid by ~0.02 px.
    EXPECT_LT(cv::norm(b->centre_px - dot.centre), 0.06) << dot.centre;
    const double area = 0.25 * CV_PI * dot.axes.width * dot.axes.height;
    EXPECT_NEAR(b->ink_area_px / area, 205.0 / 220.0, 0.08) << dot.centre;  // ink at 15
    EXPECT_NEAR(b->major_diameter_px, std::max(dot.axes.width, dot.axes.height), 1.0);
    EXPECT_NEAR(b->inertia_ratio,
                std::pow(std::min(dot.axes.width, dot.axes.height) /
                             std::max(dot.axes.width, dot.axes.height), 2),
                0.08);
    EXPECT_NEAR(b->ellipse_fill, 1.0, 0.12);
    EXPECT_NEAR(b->plate_grey, 220.0, 6.0);
    EXPECT_GT(b->mean_contrast_grey, 120.0);  // ink 205 below the plate, edges pull it down
    EXPECT_LE(b->mean_contrast_grey, b->contrast_grey);
  }
}

TEST(DotDetector, BlurKeepsTheInkAreaAndTheCentre) {
  const cv::Mat sharp = draw(pattern());
  cv::Mat blurred;
  cv::GaussianBlur(sharp, blurred, cv::Size(0, 0), 1.5);
  DotDetector detector;
  std::vector<DotBlob> a, b;
  ASSERT_TRUE(detector.detect(sharp, &a));
  ASSERT_TRUE(detector.detect(blurred, &b));
  for (const Dot& dot : pattern()) {
    const DotBlob* s = nearest(a, dot.centre, 2.0);
    const DotBlob* t = nearest(b, dot.centre, 2.0);
    ASSERT_TRUE(s != nullptr && t != nullptr) << dot.centre;
    EXPECT_LT(cv::norm(t->centre_px - dot.centre), 0.05) << dot.centre;
    EXPECT_NEAR(t->ink_area_px / s->ink_area_px, 1.0, 0.08) << dot.centre;
  }
}

TEST(DotDetector, HighlightsBesideAndBetweenDotsDoNotMoveThem) {
  cv::Mat image = draw(pattern());
  // Saturated glints: one 2 px from the big dot's edge, one between two dots, one on the edge
  // of the plate.
  for (const cv::Point& at : {cv::Point(127, 91), cv::Point(140, 93), cv::Point(339, 150)}) {
    cv::circle(image, at, 4, cv::Scalar(255), cv::FILLED, cv::LINE_AA);
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.6);
  DotDetector detector;
  std::vector<DotBlob> blobs;
  ASSERT_TRUE(detector.detect(image, &blobs));
  EXPECT_EQ(blobs.size(), pattern().size());
  for (const Dot& dot : pattern()) {
    const DotBlob* b = nearest(blobs, dot.centre, 2.0);
    ASSERT_NE(b, nullptr) << dot.centre;
    EXPECT_LT(cv::norm(b->centre_px - dot.centre), 0.1) << dot.centre;
  }
}

TEST(DotDetector, DarkBlobsOffThePlateAreRejected) {
  // Tissue-like: mid grey with darker round spots, and the dark backdrop beside the plate.
  cv::Mat image = draw(pattern(), {200, 40, 180, 220});
  cv::rectangle(image, cv::Rect(0, 0, 190, 300), cv::Scalar(130), cv::FILLED);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> x(10, 180), y(10, 290), r(3, 9), dark(60, 100);
  for (int k = 0; k < 25; ++k) {
    cv::circle(image, cv::Point(static_cast<int>(x(random)), static_cast<int>(y(random))),
               static_cast<int>(r(random)), cv::Scalar(dark(random)), cv::FILLED, cv::LINE_AA);
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.8);
  add_noise(&image, 2.5, 4);
  DotDetector detector;
  std::vector<DotBlob> blobs;
  ASSERT_TRUE(detector.detect(image, &blobs));
  for (const DotBlob& b : blobs) {
    EXPECT_GE(b.centre_px.x, 200.0) << "a blob off the plate: " << b.centre_px
                                    << " contrast " << b.contrast_grey;
  }
  int on_plate = 0;
  for (const Dot& dot : pattern()) on_plate += dot.centre.x > 205 && dot.centre.x < 375 ? 1 : 0;
  EXPECT_EQ(static_cast<int>(blobs.size()), on_plate);
}

TEST(DotDetector, RegionOfInterestAndFindNear) {
  cv::Mat image = draw(pattern());
  add_noise(&image, 2.5, 5);
  DotDetector detector;
  std::vector<DotBlob> all, inside;
  ASSERT_TRUE(detector.detect(image, &all));
  ASSERT_TRUE(detector.detect(image, cv::Rect(90, 60, 100, 60), &inside));
  ASSERT_EQ(inside.size(), 2U);  // the dots at (110, 91) and (171, 95)
  for (const DotBlob& b : inside) {
    const DotBlob* same = nearest(all, b.centre_px, 0.05);
    EXPECT_NE(same, nullptr) << "ROI result in full-image coordinates";
  }
  DotBlob found;
  EXPECT_TRUE(detector.find_near(image, {172.0, 96.5}, 15.0, 3.0, &found));
  EXPECT_LT(cv::norm(found.centre_px - cv::Point2d(170.55, 95.2)), 0.06);
  EXPECT_FALSE(detector.find_near(image, {176.0, 100.0}, 15.0, 3.0, &found)) << "too far";
  EXPECT_FALSE(detector.find_near(image, {172.0, 96.5}, 40.0, 3.0, &found)) << "wrong size";
  EXPECT_FALSE(detector.find_near(image, {-50.0, -50.0}, 15.0, 3.0, &found));
  EXPECT_FALSE(detector.detect(image, cv::Rect(500, 500, 10, 10), &inside));
}

TEST(DotDetector, RejectsImagesItCannotRead) {
  DotDetector detector;
  std::vector<DotBlob> blobs;
  for (const cv::Mat& bad : {cv::Mat(300, 400, CV_16UC1, cv::Scalar(0)),
                             cv::Mat(300, 400, CV_32FC1, cv::Scalar(0)),
                             cv::Mat(300, 400, CV_8UC4, cv::Scalar(0)), cv::Mat()}) {
    const core::Status status = detector.detect(bad, &blobs);
    ASSERT_FALSE(status);
    EXPECT_NE(status.message().find("expected"), std::string::npos) << status.message();
    EXPECT_NE(status.message().find("mono8"), std::string::npos) << status.message();
  }
  cv::Mat grey;
  const core::Status size = DotDetector::to_grey(draw(pattern()), {720, 576}, &grey);
  ASSERT_FALSE(size);
  EXPECT_NE(size.message().find("400x300, expected 720x576"), std::string::npos)
      << size.message();
  cv::Mat bgr;
  cv::cvtColor(draw(pattern()), bgr, cv::COLOR_GRAY2BGR);
  ASSERT_TRUE(detector.detect(bgr, &blobs));
  EXPECT_EQ(blobs.size(), pattern().size());
}

}  // namespace
}  // namespace endoscan::marker
