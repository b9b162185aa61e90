// Coverage of the scan region by the pCLE field of view: known geometry, both default
// patterns at 99 % or more without gaps, and a line spacing wider than the view that must
// leave gaps.
#include "endoscan/scan/coverage.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace {

using endoscan::scan::CoverageOptions;
using endoscan::scan::CoverageResult;
using endoscan::scan::LocalTrajectoryOptions;
using endoscan::scan::Pattern;
using endoscan::scan::RegionShape;
using endoscan::scan::Waypoint;

CoverageResult coverage_of(const LocalTrajectoryOptions& plan) {
  std::vector<Waypoint> w;
  auto status = endoscan::scan::plan_local_trajectory(Eigen::Isometry3d::Identity(), plan, &w);
  EXPECT_TRUE(status.is_ok()) << status.message();
  CoverageResult result;
  status = endoscan::scan::compute_coverage(w, plan, CoverageOptions{}, &result);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return result;
}

TEST(Coverage, OneViewOnKnownRegions) {
  const std::vector<Eigen::Vector2d> centre{Eigen::Vector2d::Zero()};
  CoverageResult disc;
  ASSERT_TRUE(
      endoscan::scan::compute_coverage(centre, RegionShape::kDisc, 0.24, {}, &disc).is_ok());
  EXPECT_DOUBLE_EQ(disc.covered_fraction, 1.0);
  EXPECT_EQ(disc.gap_count, 0);
  CoverageResult square;
  ASSERT_TRUE(
      endoscan::scan::compute_coverage(centre, RegionShape::kSquare, 0.24, {}, &square).is_ok());
  EXPECT_NEAR(square.covered_fraction, 3.14159265 / 4.0, 0.01);
  EXPECT_EQ(square.gap_count, 4);  // the four corners
  CoverageResult none;
  ASSERT_TRUE(endoscan::scan::compute_coverage({}, RegionShape::kSquare, 1.0, {}, &none).is_ok());
  EXPECT_EQ(none.covered_fraction, 0.0);
  EXPECT_EQ(none.gap_count, 1);
  EXPECT_NEAR(none.largest_gap_um, 1000.0, 10.0);  // the whole square: 1 mm across
}

TEST(Coverage, DefaultSpiralCoversTheDisc) {
  const CoverageResult r = coverage_of(LocalTrajectoryOptions{});
  EXPECT_GE(r.covered_fraction, 0.99);
  EXPECT_EQ(r.gap_count, 0);
  EXPECT_EQ(r.largest_gap_um, 0.0);
}

TEST(Coverage, DefaultRasterCoversTheSquare) {
  LocalTrajectoryOptions plan;
  plan.pattern = Pattern::kRaster;
  const CoverageResult r = coverage_of(plan);
  EXPECT_GE(r.covered_fraction, 0.99);
  EXPECT_EQ(r.gap_count, 0);
}

TEST(Coverage, LineSpacingWiderThanTheViewLeavesGaps) {
  for (const Pattern pattern : {Pattern::kSpiral, Pattern::kRaster}) {
    LocalTrajectoryOptions plan;
    plan.pattern = pattern;
    plan.line_spacing_um = 300.0;  // 60 um between neighbouring 240 um views
    const CoverageResult r = coverage_of(plan);
    EXPECT_LT(r.covered_fraction, 0.95) << to_string(pattern);
    EXPECT_GT(r.gap_count, 0) << to_string(pattern);
    // Raster: strips 300 - 240 = 60 um wide between rows. Spiral: the same between rings,
    // and a crescent at the rim past the spiral's end, up to Δf - fov/2 = 180 um wide (with
    // the default Δf = fov/2 the previous ring's views just reach the rim).
    const double widest_um = pattern == Pattern::kRaster ? 60.0 : 180.0;
    EXPECT_GE(r.largest_gap_um, widest_um - 20.0) << to_string(pattern);
    EXPECT_LE(r.largest_gap_um, widest_um + 10.0) << to_string(pattern);
  }
}

TEST(Coverage, RejectsBadOptions) {
  CoverageResult r;
  CoverageOptions bad;
  bad.fov_um = 0.0;
  auto status = endoscan::scan::compute_coverage({}, RegionShape::kDisc, 1.0, bad, &r);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("fov_um"), std::string::npos) << status.message();
  bad = CoverageOptions{};
  bad.cell_um = -1.0;
  status = endoscan::scan::compute_coverage({}, RegionShape::kDisc, 1.0, bad, &r);
  EXPECT_NE(status.message().find("cell_um"), std::string::npos) << status.message();
  status = endoscan::scan::compute_coverage({Eigen::Vector2d(NAN, 0.0)}, RegionShape::kDisc, 1.0,
                                            {}, &r);
  EXPECT_FALSE(status.is_ok());
}

}  // namespace
