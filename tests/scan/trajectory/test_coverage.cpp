// Coverage of the scan region by the pCLE field of view: known geometry, both default
// patterns at 99 % or more without gaps, and a line spacing wider than the view that must
// leave gaps.
#include "endoscan/scan/coverage.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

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

/// 10 um cells: the views' positions matter here, not the last per cent of the area.
CoverageOptions coarse() {
  CoverageOptions options;
  options.cell_um = 10.0;
  return options;
}

/// The default raster's in-plane positions, without those in the box (contact lost there).
std::vector<Eigen::Vector2d> raster_without(const Eigen::AlignedBox2d& lost_m) {
  LocalTrajectoryOptions plan;
  plan.pattern = Pattern::kRaster;
  std::vector<Waypoint> w;
  EXPECT_TRUE(endoscan::scan::plan_local_trajectory(Eigen::Isometry3d::Identity(), plan, &w).is_ok());
  std::vector<Eigen::Vector2d> kept;
  for (const Eigen::Vector2d& p : endoscan::scan::plane_positions(w)) {
    if (!lost_m.contains(p)) kept.push_back(p);
  }
  return kept;
}

// Contact lost over a 0.4 x 0.3 mm patch of the raster: the views chosen close it, and the
// region is covered again with them; each lies in the patch or its border, where the hole is.
TEST(GapViews, CloseTheHoleWhereContactWasLost) {
  const Eigen::AlignedBox2d lost(Eigen::Vector2d(-0.0002, 0.0001), Eigen::Vector2d(0.0002, 0.0004));
  std::vector<Eigen::Vector2d> positions = raster_without(lost);
  CoverageResult before;
  ASSERT_TRUE(endoscan::scan::compute_coverage(positions, RegionShape::kSquare, 1.5, coarse(), &before).is_ok());
  ASSERT_GT(before.gap_count, 0);
  std::vector<Eigen::Vector2d> views;
  ASSERT_TRUE(endoscan::scan::plan_gap_views(positions, RegionShape::kSquare, 1.5, coarse(), 90.0, 40, &views).is_ok());
  ASSERT_FALSE(views.empty());
  EXPECT_LE(views.size(), 12U);  // 0.4 x 0.3 mm in 180 um discs, with the rows' overlap
  const Eigen::AlignedBox2d near_hole(lost.min() - Eigen::Vector2d::Constant(120e-6),
                                      lost.max() + Eigen::Vector2d::Constant(120e-6));
  for (const Eigen::Vector2d& v : views) EXPECT_TRUE(near_hole.contains(v)) << v.transpose() * 1e6 << " um";
  positions.insert(positions.end(), views.begin(), views.end());
  CoverageResult after;
  ASSERT_TRUE(endoscan::scan::compute_coverage(positions, RegionShape::kSquare, 1.5, coarse(), &after).is_ok());
  EXPECT_EQ(after.gap_count, 0);
  EXPECT_DOUBLE_EQ(after.covered_fraction, 1.0);
}

TEST(GapViews, NoneWhenCoveredAndAtMostTheLimit) {
  std::vector<Eigen::Vector2d> views{Eigen::Vector2d::Ones()};
  ASSERT_TRUE(endoscan::scan::plan_gap_views(raster_without({}), RegionShape::kSquare, 1.5, coarse(), 90.0, 40, &views)
                  .is_ok());
  EXPECT_TRUE(views.empty());
  ASSERT_TRUE(endoscan::scan::plan_gap_views({}, RegionShape::kDisc, 1.5, coarse(), 90.0, 5, &views).is_ok());
  EXPECT_EQ(views.size(), 5U);
  EXPECT_FALSE(endoscan::scan::plan_gap_views({}, RegionShape::kDisc, 1.5, coarse(), 121.0, 5, &views).is_ok());
  EXPECT_FALSE(endoscan::scan::plan_gap_views({}, RegionShape::kDisc, 1.5, coarse(), 90.0, 0, &views).is_ok());
}

TEST(GapViews, NearestFirstVisitsEveryPointOnce) {
  const std::vector<Eigen::Vector2d> points{{3, 0}, {1, 0}, {2, 0}, {-1, 0}};
  const std::vector<Eigen::Vector2d> path = endoscan::scan::nearest_first(Eigen::Vector2d::Zero(), points);
  ASSERT_EQ(path.size(), 4U);
  EXPECT_EQ(path[0], Eigen::Vector2d(1, 0));
  EXPECT_EQ(path[1], Eigen::Vector2d(2, 0));
  EXPECT_EQ(path[2], Eigen::Vector2d(3, 0));
  EXPECT_EQ(path[3], Eigen::Vector2d(-1, 0));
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
