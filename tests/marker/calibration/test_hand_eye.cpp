// Hand-eye calibration on synthetic eye-to-hand data: exact poses recover the truth, noisy
// ones stay within a measured bound, and degenerate sets are rejected with a useful message.
#include "endoscan/marker/hand_eye.hpp"
#include "endoscan/marker/pose_errors.hpp"
#include "endoscan/marker/pose_set.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace {

using endoscan::marker::HandEyeResult;
using endoscan::marker::HandEyeSample;
using endoscan::marker::rotation_error_deg;
using endoscan::marker::solve_hand_eye;
using endoscan::marker::translation_error_mm;

constexpr double kDegToRad = EIGEN_PI / 180.0;

Eigen::Isometry3d pose(double angle_deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_deg * kDegToRad, axis.normalized()).toRotationMatrix();
  T.translation() = t_m;
  return T;
}

/// The end effector about 55 mm below the RCM, probe pointing down and away from the camera.
Eigen::Isometry3d centre_pose() {
  return pose(160.0, Eigen::Vector3d(1.0, 0.2, 0.0), Eigen::Vector3d(0.004, -0.003, -0.055));
}

struct Truth {
  Eigen::Isometry3d T_ee_marker;
  Eigen::Isometry3d T_camera_base;
};

/// A marker a few centimetres off the end effector, a camera 10-15 cm from the instrument.
Truth random_truth(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d axis_em(u(rng), u(rng), u(rng));
  const Eigen::Vector3d axis_cb(u(rng), u(rng), u(rng));
  Truth truth;
  truth.T_ee_marker = pose(90.0 + 60.0 * u(rng), axis_em,
                           Eigen::Vector3d(0.02 * u(rng), 0.02 * u(rng), 0.02 + 0.01 * u(rng)));
  truth.T_camera_base = pose(120.0 + 40.0 * u(rng), axis_cb, Eigen::Vector3d::Zero());
  const Eigen::Vector3d ee_in_camera(0.01 * u(rng), 0.01 * u(rng), 0.12 + 0.03 * u(rng));
  truth.T_camera_base.translation() =
      ee_in_camera - truth.T_camera_base.linear() * centre_pose().translation();
  return truth;
}

/// Tracker noise in the marker frame: per-axis sigma of translation and of rotation.
struct Noise {
  double trans_mm = 0.0;
  double rot_deg = 0.0;
};

Eigen::Isometry3d perturbation(const Noise& noise, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d rotvec_rad =
      noise.rot_deg * kDegToRad * Eigen::Vector3d(n(rng), n(rng), n(rng));
  const Eigen::Vector3d t_m = 1e-3 * noise.trans_mm * Eigen::Vector3d(n(rng), n(rng), n(rng));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (rotvec_rad.norm() > 0.0) {
    T.linear() = Eigen::AngleAxisd(rotvec_rad.norm(), rotvec_rad.normalized()).toRotationMatrix();
  }
  T.translation() = t_m;
  return T;
}

std::vector<HandEyeSample> make_samples(const Truth& truth,
                                        const std::vector<Eigen::Isometry3d>& T_base_ee,
                                        const Noise& noise, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<HandEyeSample> samples;
  for (const Eigen::Isometry3d& T_be : T_base_ee) {
    const Eigen::Isometry3d T_cm = truth.T_camera_base * T_be * truth.T_ee_marker;
    samples.push_back({T_be, T_cm * perturbation(noise, rng)});
  }
  return samples;
}

std::vector<HandEyeSample> default_samples(const Truth& truth, const Noise& noise,
                                           std::uint32_t seed) {
  endoscan::marker::PoseSetOptions options;
  options.seed = seed;
  return make_samples(truth, endoscan::marker::hand_eye_pose_set(centre_pose(), options), noise,
                      seed);
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(HandEye, ExactPosesRecoverTheTruth) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const Truth truth = random_truth(seed);
    HandEyeResult result;
    const auto status = solve_hand_eye(default_samples(truth, {}, seed), &result);
    ASSERT_TRUE(status) << status.message();
    EXPECT_LT(translation_error_mm(result.T_ee_marker, truth.T_ee_marker), 1e-6) << seed;
    EXPECT_LT(rotation_error_deg(result.T_ee_marker, truth.T_ee_marker), 1e-6) << seed;
    EXPECT_LT(translation_error_mm(result.T_camera_base, truth.T_camera_base), 1e-6) << seed;
    EXPECT_LT(rotation_error_deg(result.T_camera_base, truth.T_camera_base), 1e-6) << seed;
    EXPECT_LT(result.residual_trans_mm_rms, 1e-6);
    EXPECT_LT(result.residual_rot_deg_rms, 1e-6);
    EXPECT_EQ(result.samples, 12);
  }
}

// Tsai-Lenz alone is singular when the marker is turned half a turn from the end effector, as
// on the sim's adapter (x_M = -x_D, y_M = -z_D): the solver must still recover it exactly.
TEST(HandEye, MarkerHalfATurnFromTheEndEffectorIsRecovered) {
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, 0.77, -0.64),
                                      Eigen::Vector3d(0.3, -0.2, 0.93)}) {
    Truth truth = random_truth(11);
    truth.T_ee_marker.linear() = Eigen::AngleAxisd(EIGEN_PI, axis.normalized()).toRotationMatrix();
    HandEyeResult result;
    const auto status = solve_hand_eye(default_samples(truth, {}, 11), &result);
    ASSERT_TRUE(status) << status.message();
    EXPECT_LT(translation_error_mm(result.T_ee_marker, truth.T_ee_marker), 1e-6) << axis.transpose();
    EXPECT_LT(rotation_error_deg(result.T_ee_marker, truth.T_ee_marker), 1e-6) << axis.transpose();
    EXPECT_LT(result.residual_trans_mm_rms, 1e-6);
  }
}

// OpenCV's eye-in-hand API fed the eye-to-hand data: the answer must be T_E^M, not its inverse
// (which a wrong convention would give); a marker 2-3 cm off E tells the two apart.
TEST(HandEye, ResultIsEeToMarkerNotItsInverse) {
  const Truth truth = random_truth(7);
  HandEyeResult result;
  ASSERT_TRUE(solve_hand_eye(default_samples(truth, {}, 7), &result));
  EXPECT_LT(translation_error_mm(result.T_ee_marker, truth.T_ee_marker), 1e-6);
  EXPECT_GT(translation_error_mm(result.T_ee_marker, truth.T_ee_marker.inverse()), 1.0);
}

TEST(HandEye, PredictsTheMarkerAtAnUnseenPose) {
  const Truth truth = random_truth(3);
  HandEyeResult result;
  ASSERT_TRUE(solve_hand_eye(default_samples(truth, {}, 3), &result));
  const Eigen::Isometry3d unseen =
      centre_pose() * pose(13.0, Eigen::Vector3d(0.3, -1.0, 0.2), Eigen::Vector3d(0.002, 0, 0));
  const Eigen::Isometry3d want = truth.T_camera_base * unseen * truth.T_ee_marker;
  const Eigen::Isometry3d got = endoscan::marker::predict_camera_marker(result, unseen);
  EXPECT_LT(translation_error_mm(got, want), 1e-6);
  EXPECT_LT(rotation_error_deg(got, want), 1e-6);
}

/// Worst and mean errors of one estimated transform over several trials.
struct ErrorTally {
  double worst_mm = 0.0;
  double worst_deg = 0.0;
  double sum_deg = 0.0;
  void add(const Eigen::Isometry3d& got, const Eigen::Isometry3d& want) {
    worst_mm = std::max(worst_mm, translation_error_mm(got, want));
    worst_deg = std::max(worst_deg, rotation_error_deg(got, want));
    sum_deg += rotation_error_deg(got, want);
  }
};

// Tracker noise 0.1 mm and 0.2 deg per axis on the default 12 poses. Measured over 1000 seeds
// (Release, libstdc++): T_E^M error median 0.15 mm / 0.27 deg, max 0.45 mm / 0.86 deg; T_C^B
// median 0.27 mm / 0.27 deg, max 0.87 mm / 0.83 deg; residual RMS 0.11-0.24 mm and
// 0.19-0.45 deg. The bounds below sit ~1.4x above those maxima (means: ~2x the medians).
TEST(HandEye, NoisyPosesStayWithinTheMeasuredBound) {
  constexpr int kTrials = 20;
  ErrorTally ee_marker;
  ErrorTally camera_base;
  for (std::uint32_t seed = 1; seed <= kTrials; ++seed) {
    const Truth truth = random_truth(seed);
    HandEyeResult result;
    const auto status = solve_hand_eye(default_samples(truth, {0.1, 0.2}, seed), &result);
    ASSERT_TRUE(status) << status.message();
    ee_marker.add(result.T_ee_marker, truth.T_ee_marker);
    camera_base.add(result.T_camera_base, truth.T_camera_base);
    // The residuals reflect the noise (per pose about sqrt(3) sigma, less the fitted freedom).
    EXPECT_GT(result.residual_trans_mm_rms, 0.08) << seed;
    EXPECT_LT(result.residual_trans_mm_rms, 0.35) << seed;
    EXPECT_GT(result.residual_rot_deg_rms, 0.15) << seed;
    EXPECT_LT(result.residual_rot_deg_rms, 0.6) << seed;
  }
  EXPECT_LT(ee_marker.worst_mm, 0.65);
  EXPECT_LT(ee_marker.worst_deg, 1.2);
  EXPECT_LT(ee_marker.sum_deg / kTrials, 0.55);
  EXPECT_LT(camera_base.worst_mm, 1.2);
  EXPECT_LT(camera_base.worst_deg, 1.2);
  EXPECT_LT(camera_base.sum_deg / kTrials, 0.55);
}

TEST(HandEye, RejectsFewerThanThreeSamples) {
  std::vector<HandEyeSample> samples = default_samples(random_truth(1), {}, 1);
  samples.resize(2);
  HandEyeResult result;
  result.samples = -7;
  const auto status = solve_hand_eye(samples, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "at least 3 samples, got 2")) << status.message();
  EXPECT_EQ(result.samples, -7) << "the output must stay untouched on failure";
}

TEST(HandEye, RejectsNonFiniteAndNonRigidPoses) {
  std::vector<HandEyeSample> samples = default_samples(random_truth(1), {}, 1);
  samples[4].T_camera_marker.translation().y() = std::nan("");
  HandEyeResult result;
  auto status = solve_hand_eye(samples, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "sample 4: T_camera_marker has non-finite"))
      << status.message();

  samples = default_samples(random_truth(1), {}, 1);
  samples[2].T_base_ee.linear() *= 1.01;
  status = solve_hand_eye(samples, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "sample 2: T_base_ee rotation is not orthonormal"))
      << status.message();
}

TEST(HandEye, RejectsTranslationOnlyMotion) {
  std::vector<Eigen::Isometry3d> T_base_ee;
  T_base_ee.reserve(8);
  for (int i = 0; i < 8; ++i) {
    T_base_ee.push_back(centre_pose() * Eigen::Translation3d(0.001 * i, -0.002 * (i % 3), 0.0));
  }
  HandEyeResult result;
  const auto status = solve_hand_eye(make_samples(random_truth(2), T_base_ee, {}, 2), &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "barely rotates")) << status.message();
  EXPECT_TRUE(contains(status.message(), "add poses tilted")) << status.message();
}

TEST(HandEye, RejectsRotationsAboutOneAxis) {
  std::vector<Eigen::Isometry3d> T_base_ee;
  T_base_ee.reserve(8);
  for (int i = 0; i < 8; ++i) {
    T_base_ee.push_back(centre_pose() * pose(5.0 * i - 20.0, Eigen::Vector3d::UnitX(),
                                             Eigen::Vector3d(0.001 * i, 0.0, 0.0005 * (i % 2))));
  }
  HandEyeResult result;
  const auto status = solve_hand_eye(make_samples(random_truth(2), T_base_ee, {}, 2), &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "nearly one axis")) << status.message();
  EXPECT_TRUE(contains(status.message(), "second axis")) << status.message();
}

TEST(HandEye, RejectsAMarkerPoseThatDoesNotMatchItsRobotPose) {
  std::vector<HandEyeSample> samples = default_samples(random_truth(4), {}, 4);
  // A stale tracker output: sample 5 still carries the marker pose of sample 0.
  samples[5].T_camera_marker = samples[0].T_camera_marker;
  HandEyeResult result;
  const auto status = solve_hand_eye(samples, &result);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "samples 0 and 5")) << status.message();
  EXPECT_TRUE(contains(status.message(), "does not match")) << status.message();
}

TEST(HandEye, RejectsANullOutput) {
  const auto status = solve_hand_eye(default_samples(random_truth(1), {}, 1), nullptr);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "null")) << status.message();
}

}  // namespace
