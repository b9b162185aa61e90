// The servo in closed loop on a synthetic robot whose kinematics are off by 1 mm / 1 deg (the
// robot believes it reached its command; it truly sits at command · error). Kinematics only
// (KM) leaves the error at the tip; visual servoing (VS) on a camera that sees the true tip
// with 0.02 mm / 0.05 deg noise drives it onto every waypoint in a few iterations: the
// paper's Table II in miniature, printed.
#include "servo_scene.hpp"

#include "endoscan/scan/servo_law.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace {

using endoscan::scan::ServoCalibration;
using endoscan::scan::ServoInput;
using endoscan::scan::ServoLaw;
using endoscan::scan::ServoLawOptions;
using servo_test::PoseError;
using servo_test::SyntheticRobot;

constexpr double kNoiseMm = 0.02;
constexpr double kNoiseDeg = 0.05;
constexpr int kWaypoints = 40;

struct Summary {
  double trans_mean = 0.0, trans_std = 0.0, trans_max = 0.0;
  double rot_mean = 0.0, rot_std = 0.0, rot_max = 0.0;
};

Summary summarise(const std::vector<PoseError>& errors) {
  Summary s;
  const double n = static_cast<double>(errors.size());
  for (const PoseError& e : errors) {
    s.trans_mean += e.trans_mm / n;
    s.rot_mean += e.rot_deg / n;
    s.trans_max = std::max(s.trans_max, e.trans_mm);
    s.rot_max = std::max(s.rot_max, e.rot_deg);
  }
  for (const PoseError& e : errors) {
    s.trans_std += (e.trans_mm - s.trans_mean) * (e.trans_mm - s.trans_mean) / n;
    s.rot_std += (e.rot_deg - s.rot_mean) * (e.rot_deg - s.rot_mean) / n;
  }
  s.trans_std = std::sqrt(s.trans_std);
  s.rot_std = std::sqrt(s.rot_std);
  return s;
}

ServoLaw make_law(const ServoCalibration& calibration, double gain = 1.0) {
  ServoLaw law;
  ServoLawOptions options;
  options.gain = gain;
  const auto status = law.configure(options, calibration);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return law;
}

/// One VS step: the camera's pose of the tip, measured_cp, the waypoint -> the robot moves.
void vs_step(const ServoLaw& law, const Eigen::Isometry3d& desired, SyntheticRobot* robot) {
  ServoInput input;
  input.T_base_effector = robot->measured_cp();
  input.T_camera_tip = robot->camera_measurement();
  input.T_camera_tip_desired = desired;
  Eigen::Isometry3d command;
  const auto status = law.visual_command(input, &command);
  ASSERT_TRUE(status.is_ok()) << status.message();
  robot->move_to(command);
}

void km_step(const ServoLaw& law, const Eigen::Isometry3d& desired, SyntheticRobot* robot) {
  Eigen::Isometry3d command;
  const auto status = law.kinematic_command(desired, &command);
  ASSERT_TRUE(status.is_ok()) << status.message();
  robot->move_to(command);
}

/// Tip errors against the truth at every waypoint of the path, `iterations` VS steps each
/// (0: KM), starting from the KM command of the first waypoint.
std::vector<PoseError> run_path(const ServoLaw& law, int iterations, unsigned seed) {
  SyntheticRobot robot(servo_test::true_calibration(), servo_test::kinematic_error(), kNoiseMm,
                       kNoiseDeg, seed);
  const std::vector<Eigen::Isometry3d> path = servo_test::desired_path(kWaypoints);
  km_step(law, path.front(), &robot);
  std::vector<PoseError> errors;
  for (const Eigen::Isometry3d& desired : path) {
    if (iterations == 0) km_step(law, desired, &robot);
    for (int k = 0; k < iterations; ++k) vs_step(law, desired, &robot);
    errors.push_back(servo_test::pose_error(robot.true_tip_in_camera(), desired));
  }
  return errors;
}

void print_row(const char* name, const Summary& s) {
  std::printf("  %-16s trans %.4f +- %.4f mm (max %.4f)   rot %.4f +- %.4f deg (max %.4f)\n",
              name, s.trans_mean, s.trans_std, s.trans_max, s.rot_mean, s.rot_std, s.rot_max);
}

TEST(ServoClosedLoop, VisualServoingRemovesTheKinematicErrorThatKinematicsOnlyLeaves) {
  const ServoLaw law = make_law(servo_test::true_calibration());
  const Summary km = summarise(run_path(law, 0, 7));
  const Summary vs = summarise(run_path(law, 3, 7));
  std::printf("Table II in miniature (%d waypoints, kinematic error 1 mm / 1 deg, camera noise "
              "%.2f mm / %.2f deg):\n", kWaypoints, kNoiseMm, kNoiseDeg);
  print_row("KM", km);
  print_row("VS (3 iter.)", vs);
  // KM: the tip error is the kinematic error carried through the tool, T_D^E·ΔT·T_E^D, the
  // same at every waypoint: its rotation is the 1 deg, its translation 1 mm plus the lever arm.
  const ServoCalibration truth = servo_test::true_calibration();
  const Eigen::Isometry3d X = truth.T_effector_marker * truth.T_marker_tip;
  const PoseError km_truth = servo_test::pose_error(
      Eigen::Isometry3d::Identity(), X.inverse(Eigen::Isometry) * servo_test::kinematic_error() * X);
  EXPECT_NEAR(km.trans_mean, km_truth.trans_mm, 1e-9);
  EXPECT_NEAR(km.rot_mean, 1.0, 1e-9);
  EXPECT_GT(km.trans_mean, 0.9);
  // VS: down to the camera's noise.
  EXPECT_LE(vs.trans_mean, 0.05);
  EXPECT_LE(vs.rot_mean, 0.2);
  EXPECT_LE(vs.trans_max, 0.1);
  EXPECT_LE(vs.rot_max, 0.4);
}

TEST(ServoClosedLoop, WithoutNoiseVisualServoingConvergesInAFewIterations) {
  const ServoLaw law = make_law(servo_test::true_calibration());
  SyntheticRobot robot(servo_test::true_calibration(), servo_test::kinematic_error(), 0.0, 0.0, 1);
  const Eigen::Isometry3d desired = servo_test::desired_path(1).front();
  // From the KM command of a pose 1 mm / 3 deg away (from KM of the waypoint itself the first
  // correction is exactly the error's inverse, and one step is exact).
  km_step(law,
          desired * servo_test::make_pose(3.0 * servo_test::kDegToRad, {1.0, 1.0, 0.0},
                                          {0.0006, -0.0008, 0.0}),
          &robot);
  std::vector<PoseError> errors{servo_test::pose_error(robot.true_tip_in_camera(), desired)};
  for (int k = 0; k < 4; ++k) {
    vs_step(law, desired, &robot);
    errors.push_back(servo_test::pose_error(robot.true_tip_in_camera(), desired));
  }
  std::printf("VS without noise, tip error per iteration (KM first):");
  for (const PoseError& e : errors) std::printf("  %.2e mm / %.2e deg", e.trans_mm, e.rot_deg);
  std::printf("\n");
  EXPECT_GT(errors.front().trans_mm, 1.5);
  // The robot carries out each relative motion conjugated by its error (turned by 1 deg,
  // about a point 1 mm off), so each step leaves a few percent of the error (measured: 3%):
  // fast convergence, not one-step exact.
  for (std::size_t k = 1; k < errors.size(); ++k) {
    EXPECT_LT(errors[k].trans_mm, 0.05 * errors[k - 1].trans_mm + 1e-9) << "iteration " << k;
  }
  EXPECT_LT(errors[2].trans_mm, 0.005);
  EXPECT_LT(errors[2].rot_deg, 0.005);
  EXPECT_LT(errors.back().trans_mm, 1e-5);
  EXPECT_LT(errors.back().rot_deg, 1e-5);
}

TEST(ServoClosedLoop, VisualServoingToleratesAWrongCalibrationThatKinematicsOnlyDoesNot) {
  // The servo believes a hand-eye calibration off by 0.5 mm / 0.5 deg and a camera pose off
  // by 2 mm / 1 deg, on a robot without kinematic error.
  ServoCalibration believed = servo_test::true_calibration();
  believed.T_effector_marker =
      believed.T_effector_marker *
      servo_test::make_pose(0.5 * servo_test::kDegToRad, {1.0, 0.4, -0.2}, {0.0003, 0.0004, 0.0});
  believed.T_base_camera =
      believed.T_base_camera *
      servo_test::make_pose(1.0 * servo_test::kDegToRad, {-0.2, 1.0, 0.1}, {0.002, 0.0, 0.0});
  const ServoLaw law = make_law(believed);
  SyntheticRobot robot(servo_test::true_calibration(), Eigen::Isometry3d::Identity(), 0.0, 0.0, 2);
  const Eigen::Isometry3d desired = servo_test::desired_path(1).front();
  km_step(law, desired, &robot);
  const PoseError km = servo_test::pose_error(robot.true_tip_in_camera(), desired);
  for (int k = 0; k < 5; ++k) vs_step(law, desired, &robot);
  const PoseError vs = servo_test::pose_error(robot.true_tip_in_camera(), desired);
  std::printf("wrong calibration: KM %.3f mm / %.3f deg, VS (5 iter.) %.2e mm / %.2e deg\n",
              km.trans_mm, km.rot_deg, vs.trans_mm, vs.rot_deg);
  EXPECT_GT(km.trans_mm, 1.0);
  EXPECT_LT(vs.trans_mm, 1e-4);
  EXPECT_LT(vs.rot_deg, 1e-4);
}

TEST(ServoClosedLoop, AGainBelowOneAveragesTheCameraNoise) {
  const ServoLaw full = make_law(servo_test::true_calibration(), 1.0);
  const ServoLaw half = make_law(servo_test::true_calibration(), 0.5);
  const Summary vs_full = summarise(run_path(full, 8, 11));
  const Summary vs_half = summarise(run_path(half, 8, 11));
  std::printf("VS, 8 iterations per waypoint:\n");
  print_row("gain 1", vs_full);
  print_row("gain 0.5", vs_half);
  // With gain g the steady error is the noise times sqrt(g / (2 - g)): 0.58 for g = 0.5.
  EXPECT_LT(vs_half.trans_mean, 0.8 * vs_full.trans_mean);
  EXPECT_LE(vs_half.trans_mean, 0.05);
}

}  // namespace
