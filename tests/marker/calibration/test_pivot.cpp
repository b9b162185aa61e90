// Pivot calibration: the robot pivots about the probe tip (pivot_pose_set), the tracker sees the
// marker; the tip in M and the pivot in C come back exactly without noise, within a measured
// bound with it, and degenerate motions are rejected.
#include "endoscan/marker/pivot.hpp"
#include "endoscan/marker/pose_errors.hpp"
#include "endoscan/marker/pose_set.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using endoscan::marker::PivotResult;
using endoscan::marker::solve_pivot;

constexpr double kDegToRad = EIGEN_PI / 180.0;

Eigen::Isometry3d pose(double angle_deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_deg * kDegToRad, axis.normalized()).toRotationMatrix();
  T.translation() = t_m;
  return T;
}

/// The rig: camera, base, marker on the end effector, and the probe tip 12 mm beyond E on z_E.
struct Rig {
  Eigen::Isometry3d T_camera_base =
      pose(140.0, Eigen::Vector3d(0.9, -0.3, 0.1), Eigen::Vector3d(0.03, -0.02, 0.09));
  Eigen::Isometry3d T_base_ee_centre =
      pose(170.0, Eigen::Vector3d(1.0, 0.1, 0.0), Eigen::Vector3d(0.002, 0.001, -0.055));
  Eigen::Isometry3d T_ee_marker =
      pose(75.0, Eigen::Vector3d(0.2, 1.0, -0.4), Eigen::Vector3d(0.018, -0.006, -0.01));
  Eigen::Vector3d tip_in_ee_m{0.0, 0.0, 0.012};

  Eigen::Vector3d tip_in_marker_m() const { return T_ee_marker.inverse() * tip_in_ee_m; }
  Eigen::Vector3d pivot_in_camera_m() const {
    return T_camera_base * T_base_ee_centre * tip_in_ee_m;
  }
};

/// Tracked marker poses for the pivot set, with per-axis Gaussian noise in M.
std::vector<Eigen::Isometry3d> tracked_poses(const Rig& rig, double noise_mm, double noise_deg,
                                             std::uint32_t seed) {
  endoscan::marker::PoseSetOptions options;
  options.seed = seed;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Isometry3d> poses;
  for (const Eigen::Isometry3d& T_be :
       endoscan::marker::pivot_pose_set(rig.T_base_ee_centre, rig.tip_in_ee_m, options)) {
    const Eigen::Vector3d rotvec = noise_deg * kDegToRad * Eigen::Vector3d(n(rng), n(rng), n(rng));
    Eigen::Isometry3d noise = Eigen::Isometry3d::Identity();
    if (rotvec.norm() > 0.0)
      noise.linear() = Eigen::AngleAxisd(rotvec.norm(), rotvec.normalized()).toRotationMatrix();
    noise.translation() = 1e-3 * noise_mm * Eigen::Vector3d(n(rng), n(rng), n(rng));
    poses.push_back(rig.T_camera_base * T_be * rig.T_ee_marker * noise);
  }
  return poses;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(Pivot, ExactPosesRecoverTipAndPivot) {
  const Rig rig;
  PivotResult result;
  const auto status = solve_pivot(tracked_poses(rig, 0.0, 0.0, 1), &result);
  ASSERT_TRUE(status) << status.message();
  EXPECT_LT((result.tip_in_marker_m - rig.tip_in_marker_m()).norm(), 1e-9);
  EXPECT_LT((result.pivot_in_camera_m - rig.pivot_in_camera_m()).norm(), 1e-9);
  EXPECT_LT(result.residual_mm_rms, 1e-6);
  EXPECT_LT(result.residual_mm_max, 1e-6);
  EXPECT_EQ(result.samples, 12);
}

// Noise 0.1 mm and 0.2 deg per axis, 12 poses. Measured over 1000 seeds (Release, libstdc++):
// tip error median 0.18 mm, max 0.49 mm; pivot error median 0.18 mm, max 0.51 mm; residual
// RMS 0.13-0.30 mm. Bounds sit ~1.5x above the maxima.
TEST(Pivot, NoisyPosesStayWithinTheMeasuredBound) {
  const Rig rig;
  double worst_tip_mm = 0.0;
  double worst_pivot_mm = 0.0;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    PivotResult result;
    const auto status = solve_pivot(tracked_poses(rig, 0.1, 0.2, seed), &result);
    ASSERT_TRUE(status) << status.message();
    worst_tip_mm =
        std::max(worst_tip_mm, 1e3 * (result.tip_in_marker_m - rig.tip_in_marker_m()).norm());
    worst_pivot_mm =
        std::max(worst_pivot_mm, 1e3 * (result.pivot_in_camera_m - rig.pivot_in_camera_m()).norm());
    EXPECT_GT(result.residual_mm_rms, 0.08) << seed;
    EXPECT_LT(result.residual_mm_rms, 0.45) << seed;
    EXPECT_GE(result.residual_mm_max, result.residual_mm_rms) << seed;
  }
  EXPECT_LT(worst_tip_mm, 0.75);
  EXPECT_LT(worst_pivot_mm, 0.75);
}

TEST(Pivot, RejectsFewerThanFourPoses) {
  std::vector<Eigen::Isometry3d> poses = tracked_poses(Rig{}, 0.0, 0.0, 1);
  poses.resize(3);
  PivotResult result;
  result.samples = -3;
  const auto status = solve_pivot(poses, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "at least 4 poses, got 3")) << status.message();
  EXPECT_EQ(result.samples, -3) << "the output must stay untouched on failure";
}

TEST(Pivot, RejectsIdenticalRotationsAsIllConditioned) {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(8);
  for (int i = 0; i < 8; ++i) {
    poses.push_back(pose(30.0, Eigen::Vector3d(1.0, 2.0, 3.0),
                         Eigen::Vector3d(0.001 * i, 0.0005 * (i % 3), 0.1)));
  }
  PivotResult result;
  const auto status = solve_pivot(poses, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "ill-conditioned")) << status.message();
  EXPECT_TRUE(contains(status.message(), "turns only 0.00 deg")) << status.message();
}

TEST(Pivot, RejectsTooSmallASpread) {
  const Rig rig;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d axis(std::cos(i * 1.1), std::sin(i * 1.1), 0.0);
    poses.push_back(rig.T_camera_base * rig.T_base_ee_centre *
                    pose(3.0, axis, Eigen::Vector3d::Zero()) * rig.T_ee_marker);
  }
  PivotResult result;
  const auto status = solve_pivot(poses, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "ill-conditioned")) << status.message();
}

TEST(Pivot, RejectsRotationsAboutOneAxis) {
  const Rig rig;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Isometry3d turn =
        Eigen::Translation3d(rig.tip_in_ee_m) *
        pose(8.0 * i - 20.0, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero()) *
        Eigen::Translation3d(-rig.tip_in_ee_m);
    poses.push_back(rig.T_camera_base * rig.T_base_ee_centre * turn * rig.T_ee_marker);
  }
  PivotResult result;
  const auto status = solve_pivot(poses, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "nearly one axis")) << status.message();
}

TEST(Pivot, RejectsNonFinitePosesAndNullOutput) {
  std::vector<Eigen::Isometry3d> poses = tracked_poses(Rig{}, 0.0, 0.0, 1);
  poses[3](0, 3) = std::numeric_limits<double>::infinity();
  PivotResult result;
  auto status = solve_pivot(poses, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "pose 3: T_camera_marker has non-finite"))
      << status.message();
  status = solve_pivot(tracked_poses(Rig{}, 0.0, 0.0, 1), nullptr);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "null")) << status.message();
}

// T_M^D puts the probe's origin on the pivot and its axis along the tool's tip direction in E.
TEST(Pivot, ProbeTipTransformCombinesHandEyeAndPivot) {
  const Rig rig;
  PivotResult pivot;
  ASSERT_TRUE(solve_pivot(tracked_poses(rig, 0.0, 0.0, 2), &pivot));
  endoscan::marker::HandEyeResult hand_eye;
  hand_eye.T_ee_marker = rig.T_ee_marker;
  for (const Eigen::Matrix3d& R_ee_tip :
       {Eigen::Matrix3d(Eigen::Matrix3d::Identity()),
        Eigen::Matrix3d(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 1, 0).normalized()))}) {
    const Eigen::Isometry3d T_marker_tip =
        endoscan::marker::probe_tip_transform(hand_eye, R_ee_tip, pivot);
    EXPECT_TRUE(T_marker_tip.translation().isApprox(pivot.tip_in_marker_m));
    const Eigen::Matrix3d R_ee_tip_back = (rig.T_ee_marker * T_marker_tip).linear();
    EXPECT_LT((R_ee_tip_back - R_ee_tip).norm(), 1e-12);
    // Seen from the camera, the tip sits on the pivot at every pose.
    const Eigen::Isometry3d T_camera_tip = tracked_poses(rig, 0.0, 0.0, 2)[5] * T_marker_tip;
    EXPECT_LT((T_camera_tip.translation() - rig.pivot_in_camera_m()).norm(), 1e-9);
  }
}

}  // namespace

TEST(Pivot, AdapterRotationPutsTheProbeAxisUnderTheFaceTurnedByTheTilt) {
  const Eigen::Matrix3d upright = endoscan::marker::adapter_rotation_marker_tip(0.0);
  EXPECT_TRUE((upright * -Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));  // face along -y_D
  EXPECT_TRUE((upright * -Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));  // y_M up the probe
  const double tilt_rad = 40.0 * M_PI / 180.0;
  const Eigen::Matrix3d tilted = endoscan::marker::adapter_rotation_marker_tip(tilt_rad);
  EXPECT_NEAR(tilted.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((tilted * tilted.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  const Eigen::Vector3d axis_in_marker = tilted * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis_in_marker.x(), 0.0, 1e-12);
  EXPECT_NEAR(std::acos(axis_in_marker.dot(-Eigen::Vector3d::UnitY())), tilt_rad, 1e-12);
  // Tilting toward -z_D turns the face to look back up the probe: the axis leans out of the face.
  EXPECT_LT(axis_in_marker.z(), 0.0);
  endoscan::marker::PivotResult pivot;
  pivot.tip_in_marker_m = Eigen::Vector3d(0.0, -0.02, -0.0035);
  const Eigen::Isometry3d T = endoscan::marker::probe_tip_transform(tilted, pivot);
  EXPECT_TRUE(T.translation().isApprox(pivot.tip_in_marker_m));
  EXPECT_TRUE(T.linear().isApprox(tilted));
}
