// Frame quality against the renderer's true tip-to-surface distance along z_D: dark out of
// contact, the Lorentzian edge over the last ~20 um, one plateau from ~first contact to the
// 50 um pressure threshold, contrast loss beyond; the brightness ratio of adjacent frames
// along a moving line is nearly texture-free while the absolute level is not.
#include "depth_scene.hpp"

#include "endoscan/scan/frame_quality.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace {

using endoscan::scan::FrameQuality;
using endoscan::scan::FrameQualityOptions;
using endoscan::scan::measure_frame_quality;

class FrameQualityOnPhantom : public ::testing::Test {
 protected:
  FrameQualityOnPhantom()
      : surface_(depth_test::phantom_surface()),
        renderer_({}, surface_, depth_test::phantom_texture()),
        line_(surface_, 0.006, 0.002, 0.0, 0.0) {}

  /// The frame `gap_um` short of the surface (negative: pressed in) at `s_m` along the line.
  FrameQuality at(double s_m, double gap_um, std::uint64_t index = 7) {
    const double surface_um = renderer_.contact(line_.pose(s_m, 0.0)).distance_um;
    const auto pose = line_.pose(s_m, (surface_um - gap_um) * 1e-6);
    const cv::Mat frame = renderer_.render(pose, line_.velocity(1e-3, 0.0), index);
    FrameQuality q;
    EXPECT_TRUE(measure_frame_quality(frame, FrameQualityOptions{}, &q).is_ok());
    EXPECT_NEAR(renderer_.contact(pose).distance_um, gap_um, 0.01);
    return q;
  }

  endoscan::sim::Surface surface_;
  endoscan::sim::PcleRenderer renderer_;
  depth_test::ProbeLine line_;
};

TEST_F(FrameQualityOnPhantom, SeparatesDarkEdgePlateauAndOverPressure) {
  for (double s_mm : {0.0, 0.5, 1.0, 1.5, 2.0}) {
    const double s_m = s_mm * 1e-3;
    const FrameQuality plateau = at(s_m, -20.0);
    ASSERT_GT(plateau.mean_dn, 30.0);
    EXPECT_LT(at(s_m, 150.0).mean_dn, 1.0);  // dark: under detect_dn
    // The Lorentzian edge (FWHM 20 um): 1 / (1 + (gap / 10 um)^2) of the plateau at the axis,
    // monotone; the field (240 um) sees the surface's slope, which smooths the edge a little.
    double previous_dn = 0.0;
    for (double gap_um : {40.0, 20.0, 10.0, 5.0}) {
      const double mean_dn = at(s_m, gap_um).mean_dn;
      EXPECT_GT(mean_dn, previous_dn) << "s " << s_mm << " mm, gap " << gap_um;
      EXPECT_NEAR(mean_dn / plateau.mean_dn, 1.0 / (1.0 + gap_um * gap_um / 100.0), 0.15);
      previous_dn = mean_dn;
    }
    EXPECT_LT(previous_dn, 0.9 * plateau.mean_dn);  // 5 um short of contact: visibly dimmer
    // 10 um in to the pressure threshold: the same picture, brightness and contrast.
    for (double gap_um : {-10.0, -45.0}) {
      const FrameQuality q = at(s_m, gap_um);
      EXPECT_NEAR(q.mean_dn / plateau.mean_dn, 1.0, 0.03) << "gap " << gap_um;
      EXPECT_NEAR(q.contrast / plateau.contrast, 1.0, 0.03) << "gap " << gap_um;
    }
    // Over-pressure: the contrast falls as exp(-excess / 100 um), the brightness does not.
    const FrameQuality pressed = at(s_m, -100.0);
    EXPECT_NEAR(pressed.mean_dn / plateau.mean_dn, 1.0, 0.06);
    EXPECT_LT(pressed.contrast, 0.7 * plateau.contrast);
    EXPECT_GT(pressed.contrast, 0.5 * plateau.contrast);
  }
}

// Along the moving line (12.5 um per frame) the tissue's own brightness in full contact
// varies by tens of percent, but adjacent frames agree to a few percent: the depth servo's
// dither reads the ratio, never the level.
TEST_F(FrameQualityOnPhantom, AdjacentFramesAgreeWhereAbsoluteLevelsDoNot) {
  std::vector<double> means;
  means.reserve(160);
  for (int k = 0; k < 160; ++k) means.push_back(at(k * 12.5e-6, -20.0, k).mean_dn);
  const auto [low, high] = std::minmax_element(means.begin(), means.end());
  EXPECT_GT(*high / *low, 1.3);
  double worst_ratio = 1.0;
  for (std::size_t k = 1; k + 1 < means.size(); ++k) {
    const double ratio = means[k] / (0.5 * (means[k - 1] + means[k + 1]));
    worst_ratio = std::max(worst_ratio, std::max(ratio, 1.0 / ratio));
  }
  EXPECT_LT(worst_ratio, 1.05);
}

// The grid phantom's ink and holes (0.04 and 0 against the paper's 0.4-1) take up to the whole
// view and darken the frame in proportion, in full contact. The texture contrast is measured
// against the local level, so that a dark area adds neither texture nor brightness: where the
// frame keeps at least 40 % of its brightness it stays within 2x (1.8x measured; the whole-disc
// standard deviation over the mean, the earlier measure, varied 6x: 0.21-1.24), and the depth
// servo's contrast rules see the paper's fibres, not the ink's edges.
TEST(FrameQualityOnGrid, TheContrastIsThePapersWithInkAndHolesInView) {
  const auto surface = depth_test::phantom_surface(true);
  endoscan::sim::PcleRenderer renderer({}, surface, depth_test::grid_texture());
  for (const auto& [y_m, heading_rad] : {std::pair{0.0005, 0.0}, std::pair{0.0003, 0.25 * std::acos(-1.0)}}) {
    const depth_test::ProbeLine line(surface, 0.0003, y_m, 0.0, 0.0, heading_rad);
    std::vector<FrameQuality> along;
    for (int k = 0; k <= 80; ++k) {  // 1 mm: through a hole's centre, or across a crossing
      const auto pose = line.pose(k * 12.5e-6, 20e-6);
      const cv::Mat frame = renderer.render(pose, line.velocity(1e-3, 0.0), static_cast<std::uint64_t>(k));
      ASSERT_TRUE(measure_frame_quality(frame, FrameQualityOptions{}, &along.emplace_back()).is_ok());
    }
    const auto [dark, bright] = std::minmax_element(along.begin(), along.end(), [](const auto& a, const auto& b) {
      return a.mean_dn < b.mean_dn;
    });
    EXPECT_LT(dark->mean_dn, 0.4 * bright->mean_dn);  // the structures did darken the view
    double low = 1e9, high = 0.0;
    for (const FrameQuality& q : along) {
      if (q.mean_dn < 0.4 * bright->mean_dn) continue;
      low = std::min(low, q.contrast);
      high = std::max(high, q.contrast);
    }
    EXPECT_LT(high / low, 2.0) << "contrast " << low << "-" << high;
  }
}

TEST(FrameQuality, RejectsBadFramesAndOptions) {
  FrameQuality q;
  q.mean_dn = 12.0;
  EXPECT_FALSE(measure_frame_quality(cv::Mat(), FrameQualityOptions{}, &q).is_ok());
  EXPECT_FALSE(measure_frame_quality(cv::Mat(32, 32, CV_16UC1, cv::Scalar(0)), {}, &q).is_ok());
  EXPECT_FALSE(measure_frame_quality(cv::Mat(32, 32, CV_8UC3, cv::Scalar(0)), {}, &q).is_ok());
  EXPECT_FALSE(measure_frame_quality(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)), {}, &q).is_ok());
  EXPECT_EQ(q.mean_dn, 12.0);  // left alone
  const cv::Mat frame(64, 64, CV_8UC1, cv::Scalar(30));
  EXPECT_FALSE(measure_frame_quality(frame, {}, nullptr).is_ok());
  FrameQualityOptions bad;
  bad.disc_fraction = 1.5;
  const auto status = measure_frame_quality(frame, bad, &q);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("disc_fraction"), std::string::npos);
  FrameQualityOptions inverted;
  inverted.texture_scale_px = 2.5;  // within its range, but finer than the 3 px smoothing
  const auto inverted_status = measure_frame_quality(frame, inverted, &q);
  ASSERT_FALSE(inverted_status.is_ok());
  EXPECT_NE(inverted_status.message().find("texture_scale_px"), std::string::npos);
  ASSERT_TRUE(measure_frame_quality(frame, {}, &q).is_ok());
  EXPECT_NEAR(q.mean_dn, 24.0, 1e-9);  // 30 DN minus the 6 DN black level
  EXPECT_NEAR(q.contrast, 0.0, 1e-6);
}

}  // namespace
