// Pose sets for the calibration commands: within the options' limits, distinct, deterministic
// per seed, consecutive relative motions about non-parallel axes, and a pivot that holds still.
#include "endoscan/marker/pose_set.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using endoscan::marker::PoseSetOptions;

constexpr double kRadToDeg = 180.0 / EIGEN_PI;

Eigen::Isometry3d centre_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(2.9, Eigen::Vector3d(1.0, 0.3, 0.0).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.003, -0.002, -0.055);
  return T;
}

double angle_deg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * kRadToDeg; }

/// Tilt of z_E and roll about the tilted axis, recovered from a pose relative to the centre.
struct TiltRoll {
  double tilt_deg;
  double roll_deg;
};

TiltRoll tilt_roll(const Eigen::Matrix3d& R_delta) {
  const Eigen::Vector3d z = R_delta.col(2);
  const double tilt_deg = std::acos(std::clamp(z.z(), -1.0, 1.0)) * kRadToDeg;
  const Eigen::Matrix3d R_tilt =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
  return {tilt_deg, angle_deg(R_tilt.transpose() * R_delta)};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(PoseSet, DefaultOptionsAreValid) {
  EXPECT_TRUE(endoscan::marker::validate_pose_set_options(PoseSetOptions{}));
}

TEST(PoseSet, ValidationNamesTheField) {
  const auto message = [](PoseSetOptions o) {
    return endoscan::marker::validate_pose_set_options(o).message();
  };
  PoseSetOptions o;
  o.count = 3;
  EXPECT_TRUE(contains(message(o), "count must be in [4, 200], got 3")) << message(o);
  o = {};
  o.max_tilt_deg = 1.0;
  EXPECT_TRUE(contains(message(o), "max_tilt_deg")) << message(o);
  o = {};
  o.max_tilt_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(contains(message(o), "max_tilt_deg")) << message(o);
  o = {};
  o.max_roll_deg = -1.0;
  EXPECT_TRUE(contains(message(o), "max_roll_deg")) << message(o);
  o = {};
  o.max_offset_mm = 80.0;
  EXPECT_TRUE(contains(message(o), "max_offset_mm")) << message(o);
}

TEST(PoseSet, InvalidOptionsGiveNoPoses) {
  PoseSetOptions o;
  o.count = 0;
  EXPECT_TRUE(endoscan::marker::hand_eye_pose_set(centre_pose(), o).empty());
  EXPECT_TRUE(endoscan::marker::pivot_pose_set(centre_pose(), Eigen::Vector3d::Zero(), o).empty());
}

TEST(PoseSet, HandEyePosesStayWithinTheLimits) {
  PoseSetOptions o;
  o.count = 40;
  o.max_tilt_deg = 15.0;
  o.max_roll_deg = 25.0;
  o.max_offset_mm = 6.0;
  const std::vector<Eigen::Isometry3d> poses =
      endoscan::marker::hand_eye_pose_set(centre_pose(), o);
  ASSERT_EQ(poses.size(), 40U);
  for (const Eigen::Isometry3d& T : poses) {
    const Eigen::Isometry3d delta = centre_pose().inverse() * T;
    const TiltRoll tr = tilt_roll(delta.linear());
    EXPECT_LE(tr.tilt_deg, o.max_tilt_deg + 1e-9);
    EXPECT_GE(tr.tilt_deg, 0.5 * o.max_tilt_deg - 1e-9);
    EXPECT_LE(tr.roll_deg, o.max_roll_deg + 1e-9);
    EXPECT_LE(1e3 * delta.translation().norm(), o.max_offset_mm + 1e-9);
  }
}

TEST(PoseSet, HandEyePosesAreDistinct) {
  PoseSetOptions o;
  o.count = 30;
  const std::vector<Eigen::Isometry3d> poses =
      endoscan::marker::hand_eye_pose_set(centre_pose(), o);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    for (std::size_t j = i + 1; j < poses.size(); ++j) {
      EXPECT_GT(angle_deg(poses[i].linear().transpose() * poses[j].linear()), 1.0)
          << "poses " << i << " and " << j;
    }
  }
}

TEST(PoseSet, SameSeedSamePosesOtherSeedOthers) {
  PoseSetOptions o;
  const auto a = endoscan::marker::hand_eye_pose_set(centre_pose(), o);
  const auto b = endoscan::marker::hand_eye_pose_set(centre_pose(), o);
  o.seed = 2;
  const auto c = endoscan::marker::hand_eye_pose_set(centre_pose(), o);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].matrix(), b[i].matrix()) << i;
    EXPECT_FALSE(a[i].matrix().isApprox(c[i].matrix(), 1e-6)) << i;
  }
}

// Tsai-Lenz solves from the relative motions; successive ones about parallel axes add nothing.
TEST(PoseSet, ConsecutiveRelativeMotionsTurnAboutDifferentAxes) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    PoseSetOptions o;
    o.seed = seed;
    const auto poses = endoscan::marker::hand_eye_pose_set(centre_pose(), o);
    std::vector<Eigen::Vector3d> axes;
    for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
      const Eigen::AngleAxisd motion(poses[i].linear().transpose() * poses[i + 1].linear());
      EXPECT_GT(motion.angle() * kRadToDeg, 5.0) << "seed " << seed << " motion " << i;
      axes.push_back(motion.axis());
    }
    for (std::size_t i = 0; i + 1 < axes.size(); ++i) {
      const double between_deg =
          std::acos(std::min(1.0, std::abs(axes[i].dot(axes[i + 1])))) * kRadToDeg;
      EXPECT_GT(between_deg, 10.0) << "seed " << seed << " motions " << i << ", " << i + 1;
    }
  }
}

TEST(PoseSet, PivotSetHoldsTheTipStillInTheBase) {
  PoseSetOptions o;
  o.count = 16;
  const Eigen::Vector3d tip_ee_m(0.001, -0.002, 0.015);
  const Eigen::Vector3d tip_base_m = centre_pose() * tip_ee_m;
  const auto poses = endoscan::marker::pivot_pose_set(centre_pose(), tip_ee_m, o);
  ASSERT_EQ(poses.size(), 16U);
  for (const Eigen::Isometry3d& T : poses) {
    EXPECT_LT((T * tip_ee_m - tip_base_m).norm(), 1e-12);
    const TiltRoll tr = tilt_roll((centre_pose().inverse() * T).linear());
    EXPECT_LE(tr.tilt_deg, o.max_tilt_deg + 1e-9);
    EXPECT_GE(tr.tilt_deg, 0.5 * o.max_tilt_deg - 1e-9);
    EXPECT_LE(tr.roll_deg, o.max_roll_deg + 1e-9);
  }
}

TEST(PoseSet, ZeroRollAndOffsetGivePureTilts) {
  PoseSetOptions o;
  o.max_roll_deg = 0.0;
  o.max_offset_mm = 0.0;
  for (const Eigen::Isometry3d& T : endoscan::marker::hand_eye_pose_set(centre_pose(), o)) {
    const Eigen::Isometry3d delta = centre_pose().inverse() * T;
    EXPECT_LT(tilt_roll(delta.linear()).roll_deg, 1e-9);
    EXPECT_LT(delta.translation().norm(), 1e-15);
  }
}

}  // namespace
