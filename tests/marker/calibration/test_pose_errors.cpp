// Table III figures on inputs whose answers are known by hand.
#include "endoscan/marker/pose_errors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

using endoscan::marker::pose_error_stats;
using endoscan::marker::rotation_error_deg;
using endoscan::marker::translation_error_mm;

constexpr double kDegToRad = EIGEN_PI / 180.0;

Eigen::Isometry3d pose(double angle_deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_deg * kDegToRad, axis.normalized()).toRotationMatrix();
  T.translation() = t_m;
  return T;
}

TEST(PoseErrors, TranslationErrorIsTheDistanceInMillimetres) {
  const Eigen::Isometry3d a =
      pose(10.0, Eigen::Vector3d::UnitX(), Eigen::Vector3d(0.001, 0.002, 0.002));
  const Eigen::Isometry3d b = pose(50.0, Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(translation_error_mm(a, b), 3.0, 1e-12);
  EXPECT_NEAR(translation_error_mm(b, a), 3.0, 1e-12);
}

TEST(PoseErrors, RotationErrorIsTheRelativeAngle) {
  const Eigen::Vector3d axis(0.3, -0.5, 0.8);
  const Eigen::Isometry3d base = pose(37.0, Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(0.1, 0, 0));
  EXPECT_NEAR(rotation_error_deg(base, base * pose(25.0, axis, Eigen::Vector3d::Zero())), 25.0,
              1e-10);
  EXPECT_NEAR(rotation_error_deg(base * pose(25.0, axis, Eigen::Vector3d::Zero()), base), 25.0,
              1e-10);
  EXPECT_NEAR(rotation_error_deg(base, base * pose(180.0, axis, Eigen::Vector3d::Zero())), 180.0,
              1e-6);
  EXPECT_NEAR(rotation_error_deg(base, base * pose(1e-6, axis, Eigen::Vector3d::Zero())), 1e-6,
              1e-12);
  EXPECT_EQ(rotation_error_deg(base, base), 0.0);
}

// Errors of 1, 2 and 3 (mm and deg): MAE 2, population STD sqrt(2/3), RMSE sqrt(14/3).
TEST(PoseErrors, StatsOnKnownErrors) {
  std::vector<Eigen::Isometry3d> truth;
  std::vector<Eigen::Isometry3d> estimated;
  const std::vector<Eigen::Vector3d> directions = {
      Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 0.6, 0.8), Eigen::Vector3d(-0.8, 0, 0.6)};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Isometry3d T =
        pose(20.0 * i, Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.01 * i, 0, 0.1));
    truth.push_back(T);
    Eigen::Isometry3d off =
        T * pose(i + 1.0, directions[static_cast<std::size_t>(2 - i)], Eigen::Vector3d::Zero());
    off.translation() += 1e-3 * (i + 1.0) * directions[static_cast<std::size_t>(i)];
    estimated.push_back(off);
  }
  const auto stats = pose_error_stats(estimated, truth);
  EXPECT_EQ(stats.count, 3);
  EXPECT_NEAR(stats.trans_mm_mae, 2.0, 1e-9);
  EXPECT_NEAR(stats.trans_mm_std, std::sqrt(2.0 / 3.0), 1e-9);
  EXPECT_NEAR(stats.trans_mm_rmse, std::sqrt(14.0 / 3.0), 1e-9);
  EXPECT_NEAR(stats.rot_deg_mae, 2.0, 1e-9);
  EXPECT_NEAR(stats.rot_deg_std, std::sqrt(2.0 / 3.0), 1e-9);
  EXPECT_NEAR(stats.rot_deg_rmse, std::sqrt(14.0 / 3.0), 1e-9);
}

TEST(PoseErrors, MismatchedOrEmptyListsGiveNoFigures) {
  const std::vector<Eigen::Isometry3d> one(1, Eigen::Isometry3d::Identity());
  const std::vector<Eigen::Isometry3d> two(2, Eigen::Isometry3d::Identity());
  for (const auto& stats : {pose_error_stats(one, two), pose_error_stats({}, {})}) {
    EXPECT_EQ(stats.count, 0);
    EXPECT_TRUE(std::isnan(stats.trans_mm_mae));
    EXPECT_TRUE(std::isnan(stats.trans_mm_rmse));
    EXPECT_TRUE(std::isnan(stats.rot_deg_std));
  }
}

TEST(PoseErrors, IdenticalPosesGiveZeros) {
  const std::vector<Eigen::Isometry3d> poses = {
      pose(10, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.1, 0.2, 0.3)),
      pose(70, Eigen::Vector3d::UnitY(), Eigen::Vector3d(-0.1, 0.0, 0.3))};
  const auto stats = pose_error_stats(poses, poses);
  EXPECT_EQ(stats.count, 2);
  EXPECT_EQ(stats.trans_mm_rmse, 0.0);
  EXPECT_EQ(stats.rot_deg_rmse, 0.0);
}

}  // namespace
