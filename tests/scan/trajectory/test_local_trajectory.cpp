// The paper's local patterns checked numerically: the Archimedean spiral's K, step length, ring
// spacing and last radius from the equations, and the raster's rows, steps, overshoot and
// turns outside the region; both posed on the tangent plane of a tilted start pose.
#include "endoscan/scan/local_trajectory.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

using endoscan::scan::LocalTrajectoryOptions;
using endoscan::scan::Pattern;
using endoscan::scan::Waypoint;

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d tilted_start() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.3, -1.0, 0.2).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.012, -0.004, 0.115);
  return T;
}

std::vector<Waypoint> plan(const LocalTrajectoryOptions& options) {
  std::vector<Waypoint> waypoints;
  const auto status = endoscan::scan::plan_local_trajectory(tilted_start(), options, &waypoints);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return waypoints;
}

double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + s * ab)).norm();
}

TEST(Spiral, CountAndLastRadiusFollowThePaper) {
  LocalTrajectoryOptions options;  // w 1.5 mm, Δf 120 um, Δl 20 um
  const double b = 120e-6 / (2.0 * kPi);
  const double l_sp = b / 2.0 * std::pow(1.5e-3 / (2.0 * b), 2.0);
  const int K = static_cast<int>(std::floor(l_sp / 20e-6));
  EXPECT_EQ(K, 736);  // l_sp = w^2 / 8b = 14.73 mm
  const auto p = endoscan::scan::spiral_parameters(options);
  EXPECT_NEAR(p.b_m, b, 1e-15);
  EXPECT_NEAR(p.length_m, l_sp, 1e-12);
  EXPECT_EQ(p.last_index, K);
  const std::vector<Waypoint> w = plan(options);
  ASSERT_EQ(w.size(), static_cast<std::size_t>(K + 1));
  EXPECT_NEAR(w.front().plane_xy_m.norm(), 0.0, 1e-15);
  EXPECT_NEAR(w.back().plane_xy_m.norm(), 0.75e-3, 0.01 * 0.75e-3);
  EXPECT_LE(w.back().plane_xy_m.norm(), 0.75e-3 + 1e-12);
  // θ_k = sqrt(2kΔl/b), r_k = bθ_k at an arbitrary k.
  const double theta = std::sqrt(2.0 * 400 * 20e-6 / b);
  EXPECT_NEAR(
      (w[400].plane_xy_m - b * theta * Eigen::Vector2d(std::cos(theta), std::sin(theta))).norm(),
      0.0, 1e-12);
}

TEST(Spiral, StepsAreDeltaLAfterTheFirstTurn) {
  LocalTrajectoryOptions options;
  const std::vector<Waypoint> w = plan(options);
  const double b = 120e-6 / (2.0 * kPi);
  double worst = 0.0;
  for (std::size_t k = 1; k < w.size(); ++k) {
    if (w[k - 1].plane_xy_m.norm() < b * 2.0 * kPi) continue;  // θ < 2π: bθ²/2 underestimates arc
    worst = std::max(worst, std::abs((w[k].plane_xy_m - w[k - 1].plane_xy_m).norm() / 20e-6 - 1.0));
  }
  EXPECT_LT(worst, 0.03);
  EXPECT_NEAR(w.back().arc_length_m, 736 * 20e-6, 0.03 * 736 * 20e-6);
}

TEST(Spiral, RingsAreDeltaFApart) {
  LocalTrajectoryOptions options;
  options.width_mm = 2.0;
  const std::vector<Waypoint> w = plan(options);
  const double b = 120e-6 / (2.0 * kPi);
  std::vector<double> theta(w.size());
  for (std::size_t k = 0; k < w.size(); ++k) theta[k] = w[k].plane_xy_m.norm() / b;
  double lo = 1.0;
  double hi = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (theta[k] < 4.0 * kPi) continue;
    double nearest = 1.0;
    for (std::size_t j = 1; j < k; ++j) {
      if (std::abs(theta[j] - (theta[k] - 2.0 * kPi)) > 0.5) continue;
      nearest = std::min(nearest,
                         segment_distance(w[k].plane_xy_m, w[j - 1].plane_xy_m, w[j].plane_xy_m));
    }
    lo = std::min(lo, nearest / 120e-6);
    hi = std::max(hi, nearest / 120e-6);
  }
  EXPECT_GT(lo, 0.98);  // the normal distance is Δf·cos(pitch), pitch = atan(1/θ)
  EXPECT_LT(hi, 1.005);
}

TEST(Spiral, StaysOnTheTangentPlaneAtTheStartOrientation) {
  const std::vector<Waypoint> w = plan(LocalTrajectoryOptions{});
  const Eigen::Isometry3d start = tilted_start();
  for (const Waypoint& p : w) {
    EXPECT_EQ(p.pattern, Pattern::kSpiral);
    EXPECT_TRUE(p.in_region);
    EXPECT_TRUE(p.pose.linear().isApprox(start.linear(), 1e-12));
    const Eigen::Vector3d local = start.inverse() * p.pose.translation();
    EXPECT_NEAR(local.z(), 0.0, 1e-12);
    EXPECT_NEAR((local.head<2>() - p.plane_xy_m).norm(), 0.0, 1e-12);
  }
}

TEST(Raster, RowsDeltaFApartPointsDeltaLApartWithOvershoot) {
  LocalTrajectoryOptions options;
  options.pattern = Pattern::kRaster;
  const std::vector<Waypoint> w = plan(options);
  const double half_w = 0.75e-3;
  const double overshoot = 0.2e-3;
  int rows = 0;
  for (const Waypoint& p : w) rows = std::max(rows, p.row + 1);
  EXPECT_EQ(rows, 13);  // floor(1500 / 120) + 1, spanning 1.44 mm of the 1.5
  std::vector<std::vector<Eigen::Vector2d>> by_row(static_cast<std::size_t>(rows));
  for (const Waypoint& p : w) {
    if (p.row >= 0) by_row[static_cast<std::size_t>(p.row)].push_back(p.plane_xy_m);
  }
  for (int r = 0; r < rows; ++r) {
    const auto& row = by_row[static_cast<std::size_t>(r)];
    ASSERT_GE(row.size(), 2u);
    EXPECT_NEAR(row.front().y(), -0.72e-3 + r * 120e-6, 1e-12);
    for (std::size_t i = 1; i < row.size(); ++i) {
      EXPECT_NEAR((row[i] - row[i - 1]).norm(), 20e-6, 1e-12);
      EXPECT_NEAR(row[i].y(), row.front().y(), 1e-15);
    }
    EXPECT_GE(std::abs(row.front().x()), half_w + overshoot - 1e-12);  // lead-in
    EXPECT_GE(std::abs(row.back().x()), half_w + overshoot - 1e-12);   // lead-out
    EXPECT_LT(row.front().x() * row.back().x(), 0.0);                  // crosses the region
  }
}

TEST(Raster, TurnsRunOutsideTheRegion) {
  LocalTrajectoryOptions options;
  options.pattern = Pattern::kRaster;
  const std::vector<Waypoint> w = plan(options);
  // The lead-in: from the start position (the centre) to the first row, Δl apart.
  std::size_t first_row = 0;
  while (first_row < w.size() && w[first_row].row < 0) ++first_row;
  ASSERT_LT(first_row, w.size());
  EXPECT_NEAR(w.front().plane_xy_m.norm(), 0.0, 1e-15);
  EXPECT_EQ(first_row, 60u);  // |(-0.95, -0.72) mm| = 1.19 mm in <= 20 um steps
  int turn_points = 0;
  for (std::size_t i = 1; i < w.size(); ++i) {
    EXPECT_LE((w[i].plane_xy_m - w[i - 1].plane_xy_m).norm(), 20e-6 + 1e-12);
  }
  for (std::size_t i = first_row; i < w.size(); ++i) {
    if (w[i].row >= 0) continue;
    ++turn_points;
    EXPECT_FALSE(w[i].in_region);
    EXPECT_GT(std::abs(w[i].plane_xy_m.x()), 0.75e-3 + 0.2e-3);
  }
  EXPECT_EQ(turn_points, 12 * 9);  // 12 half circles of π·60 um, 10 arcs of <= 20 um each
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (i >= first_row && w[i].in_region) {
      EXPECT_GE(w[i].row, 0);
    }
    EXPECT_EQ(w[i].pattern, Pattern::kRaster);
  }
}

}  // namespace
