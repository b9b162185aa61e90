// Laying mosaics onto the surface. The surface is the simulator's kidney phantom (dome and
// ripple), sampled as the stereo reconstruction would be (0.2 mm apart, normals from the
// shape); the probe touches it at a known point with its axis along the inward normal. A
// mosaic pixel (du, dv) from the origin is where the probe's tip was after sliding (du, dv)
// along the start's tangent plane while touching the tissue: the truth is the tangent-plane
// point moved along the axis onto the true surface.
#include "endoscan/fusion/mosaic_fusion.hpp"
#include "endoscan/sim/surface.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using endoscan::fusion::FusedPoint;
using endoscan::fusion::FusionOptions;
using endoscan::fusion::FusionUpdate;
using endoscan::fusion::MosaicFusion;
using endoscan::fusion::MosaicView;
using endoscan::fusion::SurfaceSample;

constexpr double kSpacingM = 0.2e-3;

endoscan::sim::Surface phantom() {
  endoscan::sim::SurfaceConfig config;  // the kidney phantom's dome
  config.ripple_amplitude = 0.00025;
  config.seed = 1;
  return endoscan::sim::Surface(config, endoscan::sim::Pose::Identity());
}

/// Samples of `surface` over a square `half_m` around (x0, y0), depth noise `noise_m` (sd).
std::vector<SurfaceSample> sample(const endoscan::sim::Surface& surface, double x0, double y0, double half_m,
                                  double noise_m = 0.0) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, noise_m);
  std::vector<SurfaceSample> samples;
  const auto n = static_cast<int>(std::lround(half_m / kSpacingM));
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      const double x = x0 + kSpacingM * i;
      const double y = y0 + kSpacingM * j;
      SurfaceSample s;
      s.point = Eigen::Vector3d(x, y, surface.height(x, y) + (noise_m > 0.0 ? noise(rng) : 0.0)).cast<float>();
      s.normal = surface.normal(x, y).cast<float>();
      samples.push_back(s);
    }
  }
  return samples;
}

/// T_C^I of a region whose first frame the probe took touching the surface at (x, y): z_I
/// into the tissue, x_I and y_I on the tangent plane.
Eigen::Isometry3d touching_at(const endoscan::sim::Surface& surface, double x, double y) {
  const Eigen::Vector3d n = surface.normal(x, y);
  const Eigen::Vector3d z = -n;
  const Eigen::Vector3d x_axis = Eigen::Vector3d::UnitY().cross(z).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x_axis;
  T.linear().col(1) = z.cross(x_axis);
  T.linear().col(2) = z;
  T.translation() = Eigen::Vector3d(x, y, surface.height(x, y));
  return T;
}

/// The true surface under the tangent-plane point p along `axis` (bisection on the height).
Eigen::Vector3d true_surface_along(const endoscan::sim::Surface& surface, const Eigen::Vector3d& p,
                                   const Eigen::Vector3d& axis) {
  auto above = [&](double t) {
    const Eigen::Vector3d q = p + t * axis;
    return q.z() - surface.height(q.x(), q.y());
  };
  double low = -2e-3, high = 2e-3;  // above(-2 mm) > 0 > above(2 mm): the axis points down
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (low + high);
    (above(mid) > 0.0 ? low : high) = mid;
  }
  return p + 0.5 * (low + high) * axis;
}

/// A mosaic `size_px` square, 1.6 um a pixel (the 2048 px preview of a 3 mm region), every
/// pixel imaged with a value that names its column, origin at the centre.
MosaicView mosaic(const std::string& region, const Eigen::Isometry3d& T_camera_image, int size_px = 200) {
  MosaicView view;
  view.region_id = region;
  view.image = cv::Mat(size_px, size_px, CV_8UC1);
  for (int v = 0; v < size_px; ++v) {
    for (int u = 0; u < size_px; ++u) view.image.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(1 + u % 250);
  }
  view.um_per_px = 1.6;
  view.origin_px = cv::Point2d(0.5 * (size_px - 1), 0.5 * (size_px - 1));
  view.T_camera_image = T_camera_image;
  view.origin_known = true;
  return view;
}

/// Fuses one mosaic and returns its largest distance to the true surface point under each
/// pixel, and their mean.
void expect_on_true_surface(double noise_m, double tolerance_m) {
  const auto surface = phantom();
  const double x0 = 0.004, y0 = -0.003;  // on the dome's flank: the tangent plane is tilted
  MosaicFusion fusion;
  ASSERT_TRUE(fusion.configure(FusionOptions{}));
  ASSERT_TRUE(fusion.set_surface(sample(surface, x0, y0, 3e-3, noise_m)));
  const Eigen::Isometry3d T = touching_at(surface, x0, y0);
  MosaicView view = mosaic("r1", T, 1500);  // 2.4 mm: the tangent plane leaves the dome by ~0.1 mm
  FusionUpdate update;
  ASSERT_TRUE(fusion.update(view, &update));
  ASSERT_EQ(update.off_surface, 0U);
  const auto& points = fusion.regions().at("r1");
  ASSERT_EQ(points.size(), view.image.total() / static_cast<std::size_t>(update.stride_px * update.stride_px) + 0U);
  double worst_m = 0.0, sum_m = 0.0, departure_m = 0.0;
  std::size_t i = 0;
  for (int v = 0; v < view.image.rows; v += update.stride_px) {
    for (int u = 0; u < view.image.cols; u += update.stride_px, ++i) {
      const Eigen::Vector3d on_plane =
          T * Eigen::Vector3d((u - view.origin_px.x) * 1.6e-6, (v - view.origin_px.y) * 1.6e-6, 0.0);
      const Eigen::Vector3d truth = true_surface_along(surface, on_plane, T.linear().col(2));
      const double error_m = (points[i].xyz.cast<double>() - truth).norm();
      worst_m = std::max(worst_m, error_m);
      sum_m += error_m;
      departure_m = std::max(departure_m, (truth - on_plane).norm());
    }
  }
  std::printf("[fusion] noise %.0f um: error mean %.1f um, max %.1f um (the surface leaves the plane by %.0f um)\n",
              noise_m * 1e6, 1e6 * sum_m / static_cast<double>(i), 1e6 * worst_m, 1e6 * departure_m);
  EXPECT_GT(departure_m, 20e-6);  // the surface is curved here: laying the pixels does matter
  EXPECT_LT(worst_m, tolerance_m);
}

// Exact samples: what is left is the local plane through 8 samples 0.2 mm apart against a dome
// of ~10 mm radius with 0.25 mm ripple, a sag of a few micrometres. Held at 10 um.
TEST(MosaicFusion, APixelLandsOnTheSurfaceUnderTheTipThatImagedIt) { expect_on_true_surface(0.0, 10e-6); }

// With the stereo surface's depth noise (50 um sd per sample) the 8-sample plane's height is
// good to 50 / sqrt(8) = 18 um (sd), its tilt adds a few more: held at 4 sd, 80 um, well under
// the reconstruction's own error (0.2-0.3 mm against the phantom).
TEST(MosaicFusion, WithTheReconstructionsNoiseThePixelIsWithinItsAverage) { expect_on_true_surface(50e-6, 80e-6); }

TEST(MosaicFusion, RegionsAccumulateAndAreForgottenOneByOne) {
  const auto surface = phantom();
  MosaicFusion fusion;
  ASSERT_TRUE(fusion.configure(FusionOptions{}));
  ASSERT_TRUE(fusion.set_surface(sample(surface, 0.0, 0.0, 5e-3)));
  ASSERT_TRUE(fusion.update(mosaic("a", touching_at(surface, -0.002, 0.0)), nullptr));
  ASSERT_TRUE(fusion.update(mosaic("b", touching_at(surface, 0.002, 0.001)), nullptr));
  EXPECT_EQ(fusion.regions().size(), 2U);
  EXPECT_EQ(fusion.points().size(), 2U * 200U * 200U);
  EXPECT_NEAR(fusion.regions().at("a").front().xyz.x(), -0.002 + 0.16e-3, 0.05e-3);  // x_I is -x here
  fusion.remove("a");
  EXPECT_EQ(fusion.points().size(), 200U * 200U);
}

// The canvas grows by whole pixels around what is already there: only the lattice nodes of
// the new part are searched for on the surface, the old pixels keep their places exactly (and
// the cache is dropped when the pose changes). 200 px at 1.6 um with nodes every 25 um (16 px):
// 13 x 13 cells, 14 x 14 nodes.
TEST(MosaicFusion, AGrowingMosaicSearchesOnlyItsNewPart) {
  const auto surface = phantom();
  MosaicFusion fusion;
  ASSERT_TRUE(fusion.configure(FusionOptions{}));
  ASSERT_TRUE(fusion.set_surface(sample(surface, 0.0, 0.0, 3e-3)));
  MosaicView view = mosaic("r", touching_at(surface, 0.001, 0.0));
  FusionUpdate first;
  ASSERT_TRUE(fusion.update(view, &first));
  EXPECT_EQ(first.points, 200U * 200U);
  EXPECT_GE(first.projected, 13U * 13U);
  EXPECT_LE(first.projected, 15U * 15U);
  FusionUpdate again;
  ASSERT_TRUE(fusion.update(view, &again));
  EXPECT_EQ(again.projected, 0U);
  const std::vector<FusedPoint> before = fusion.regions().at("r");
  MosaicView grown = view;
  cv::copyMakeBorder(view.image, grown.image, 32, 0, 48, 0, cv::BORDER_CONSTANT, cv::Scalar(120));
  grown.origin_px += cv::Point2d(48.0, 32.0);
  FusionUpdate second;
  ASSERT_TRUE(fusion.update(grown, &second));
  EXPECT_EQ(second.points, 232U * 248U);
  EXPECT_GT(second.projected, 0U);
  EXPECT_LT(second.projected, first.projected / 2);  // a band 2-3 nodes wide on two sides
  // The old pixel (0, 0) is now at (48, 32) of the grown image: the same point.
  const FusedPoint& moved = fusion.regions().at("r")[32 * 248 + 48];
  EXPECT_EQ(moved.xyz, before.front().xyz);
  grown.T_camera_image.translation().x() += 1e-4;
  FusionUpdate third;
  ASSERT_TRUE(fusion.update(grown, &third));
  EXPECT_GT(third.projected, first.projected);
}

TEST(MosaicFusion, TheStrideGrowsToKeepARegionWithinItsPointBudget) {
  const auto surface = phantom();
  MosaicFusion fusion;
  FusionOptions options;
  options.max_points_per_region = 10000;
  ASSERT_TRUE(fusion.configure(options));
  ASSERT_TRUE(fusion.set_surface(sample(surface, 0.0, 0.0, 3e-3)));
  FusionUpdate update;
  ASSERT_TRUE(fusion.update(mosaic("r", touching_at(surface, 0.0, 0.0), 400), &update));
  EXPECT_EQ(update.stride_px, 4);  // 160000 pixels in 10000 points
  EXPECT_LE(update.points, 10000U);
  EXPECT_EQ(update.points, 100U * 100U);
}

TEST(MosaicFusion, BadInputIsRefusedWithAReasonAndKeepsThePoints) {
  const auto surface = phantom();
  MosaicFusion fusion;
  ASSERT_TRUE(fusion.configure(FusionOptions{}));
  MosaicView view = mosaic("r", touching_at(surface, 0.0, 0.0));
  const auto no_surface = fusion.update(view, nullptr);
  ASSERT_FALSE(no_surface);
  EXPECT_NE(no_surface.message().find("no surface"), std::string::npos) << no_surface.message();
  EXPECT_FALSE(fusion.set_surface({}));
  ASSERT_TRUE(fusion.set_surface(sample(surface, 0.0, 0.0, 3e-3)));
  ASSERT_TRUE(fusion.update(view, nullptr));
  MosaicView no_origin = view;
  no_origin.origin_known = false;
  const auto s = fusion.update(no_origin, nullptr);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("no origin pose"), std::string::npos) << s.message();
  MosaicView colour = view;
  colour.image = cv::Mat(10, 10, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_FALSE(fusion.update(colour, nullptr));
  MosaicView nan_pose = view;
  nan_pose.T_camera_image.translation().x() = std::nan("");
  EXPECT_FALSE(fusion.update(nan_pose, nullptr));
  EXPECT_EQ(fusion.regions().at("r").size(), 200U * 200U);  // still the last good update's
  FusionOptions bad;
  bad.stride_px = 0;
  const auto refused = fusion.configure(bad);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("stride_px"), std::string::npos);
}

// A region whose origin is 5 mm from the reconstructed patch: nothing is laid, and the update
// says how many imaged pixels had no surface under them.
TEST(MosaicFusion, ARegionOffTheSurfaceLaysNothingAndSaysSo) {
  const auto surface = phantom();
  MosaicFusion fusion;
  ASSERT_TRUE(fusion.configure(FusionOptions{}));
  ASSERT_TRUE(fusion.set_surface(sample(surface, 0.0, 0.0, 1e-3)));
  FusionUpdate update;
  ASSERT_TRUE(fusion.update(mosaic("far", touching_at(surface, 0.006, 0.0)), &update));
  EXPECT_EQ(update.points, 0U);
  EXPECT_EQ(update.off_surface, 200U * 200U);
}

}  // namespace
