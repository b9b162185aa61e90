// The servo formulas: the paper's six-term product equals the law's command; current ==
// desired gives back T_B^E; T_D^D* carries the current tip onto the waypoint; with a perfect
// calibration and no kinematic error VS and KM agree; the gain takes that fraction of the
// correction; modes parse.
#include "servo_scene.hpp"

#include "endoscan/scan/pose_interpolation.hpp"
#include "endoscan/scan/servo_law.hpp"
#include "endoscan/scan/servo_transforms.hpp"

#include <gtest/gtest.h>

namespace {

using endoscan::scan::ServoCalibration;
using endoscan::scan::ServoInput;
using endoscan::scan::ServoLaw;
using endoscan::scan::ServoLawOptions;
using endoscan::scan::ServoMode;
using servo_test::make_pose;

ServoLaw configured_law(double gain = 1.0, ServoMode mode = ServoMode::kVisual) {
  ServoLaw law;
  ServoLawOptions options;
  options.gain = gain;
  options.mode = mode;
  const auto status = law.configure(options, servo_test::true_calibration());
  EXPECT_TRUE(status.is_ok()) << status.message();
  return law;
}

/// A consistent state: measured_cp and the camera's tip pose agree with the calibration.
ServoInput consistent_input(const Eigen::Isometry3d& desired) {
  const ServoCalibration c = servo_test::true_calibration();
  ServoInput input;
  input.T_base_effector = make_pose(0.7, {1.0, -0.5, 0.3}, {0.02, 0.05, -0.11});
  input.T_camera_tip = c.T_base_camera.inverse(Eigen::Isometry) * input.T_base_effector *
                       c.T_effector_marker * c.T_marker_tip;
  input.T_camera_tip_desired = desired;
  return input;
}

Eigen::Isometry3d offset_desired(const ServoInput& input) {
  return input.T_camera_tip * make_pose(0.08, {0.3, 0.2, 1.0}, {0.0012, -0.0007, 0.0004});
}

TEST(ServoLaw, TipCorrectionCarriesTheCurrentTipOntoTheWaypoint) {
  const Eigen::Isometry3d current = make_pose(0.4, {1.0, 2.0, 3.0}, {0.01, 0.02, 0.15});
  const Eigen::Isometry3d desired = make_pose(0.5, {1.0, 2.2, 2.9}, {0.011, 0.019, 0.151});
  const Eigen::Isometry3d T_tip_tip_desired = endoscan::scan::tip_correction(current, desired);
  EXPECT_TRUE((current * T_tip_tip_desired).isApprox(desired, 1e-14));
}

TEST(ServoLaw, CurrentEqualToDesiredCommandsTheCurrentEffectorPose) {
  const ServoLaw law = configured_law();
  ServoInput input = consistent_input(Eigen::Isometry3d::Identity());
  input.T_camera_tip_desired = input.T_camera_tip;
  Eigen::Isometry3d command;
  ASSERT_TRUE(law.visual_command(input, &command).is_ok());
  EXPECT_TRUE(command.isApprox(input.T_base_effector, 1e-14));
  // Whatever the camera and measured_cp say, as long as the tip is on the waypoint.
  input.T_base_effector = make_pose(2.0, {0.0, 1.0, 1.0}, {0.3, -0.2, 0.1});
  ASSERT_TRUE(law.visual_command(input, &command).is_ok());
  EXPECT_TRUE(command.isApprox(input.T_base_effector, 1e-14));
}

TEST(ServoLaw, CommandIsThePapersFormulaTermByTerm) {
  const ServoLaw law = configured_law();
  ServoInput input = consistent_input(Eigen::Isometry3d::Identity());
  input.T_camera_tip_desired = offset_desired(input);
  input.T_camera_tip = input.T_camera_tip * make_pose(0.02, {1.0, 0.0, 0.0}, {0.0002, 0.0, 0.0});
  Eigen::Isometry3d command;
  ASSERT_TRUE(law.visual_command(input, &command).is_ok());
  const ServoCalibration c = servo_test::true_calibration();
  const Eigen::Isometry3d paper = endoscan::scan::paper_servo_command(
      input.T_base_effector, c.T_effector_marker, c.T_marker_tip,
      endoscan::scan::tip_correction(input.T_camera_tip, input.T_camera_tip_desired),
      c.T_marker_tip, c.T_effector_marker);
  EXPECT_TRUE(command.isApprox(paper, 1e-14));
  // The rigid-tool shortcut T_B^E · T_E^D · T_D^D* · (T_E^D)^-1.
  const Eigen::Isometry3d& X = law.T_effector_tip();
  const Eigen::Isometry3d shortcut =
      input.T_base_effector * X *
      endoscan::scan::tip_correction(input.T_camera_tip, input.T_camera_tip_desired) *
      X.inverse(Eigen::Isometry);
  EXPECT_TRUE(command.isApprox(shortcut, 1e-13));
  // The command is rigid.
  EXPECT_TRUE((command.linear().transpose() * command.linear())
                  .isApprox(Eigen::Matrix3d::Identity(), 1e-12));
}

TEST(ServoLaw, PerfectCalibrationWithoutErrorGivesTheSameCommandInBothModes) {
  const ServoLaw vs = configured_law(1.0, ServoMode::kVisual);
  const ServoLaw km = configured_law(1.0, ServoMode::kKinematic);
  for (const Eigen::Isometry3d& desired : servo_test::desired_path(5)) {
    const ServoInput input = consistent_input(desired);
    Eigen::Isometry3d vs_command;
    Eigen::Isometry3d km_command;
    ASSERT_TRUE(vs.command(input, &vs_command).is_ok());
    ASSERT_TRUE(km.command(input, &km_command).is_ok());
    EXPECT_TRUE(vs_command.isApprox(km_command, 1e-12));
    EXPECT_LT((vs_command.translation() - km_command.translation()).norm(), 1e-12);
    // And KM puts the tip on the waypoint: T_C^B · T_B^E* · T_E^D = T_C^D*.
    const ServoCalibration c = servo_test::true_calibration();
    EXPECT_TRUE((c.T_base_camera.inverse(Eigen::Isometry) * km_command * km.T_effector_tip())
                    .isApprox(desired, 1e-12));
  }
}

TEST(ServoLaw, GainTakesThatFractionOfTheCorrection) {
  for (const double gain : {1.0, 0.5, 0.25}) {
    const ServoLaw law = configured_law(gain);
    ServoInput input = consistent_input(Eigen::Isometry3d::Identity());
    input.T_camera_tip_desired = offset_desired(input);
    Eigen::Isometry3d command;
    ASSERT_TRUE(law.visual_command(input, &command).is_ok());
    // The tip after the command, on a robot without error.
    const ServoCalibration c = servo_test::true_calibration();
    const Eigen::Isometry3d tip =
        c.T_base_camera.inverse(Eigen::Isometry) * command * law.T_effector_tip();
    const servo_test::PoseError before =
        servo_test::pose_error(input.T_camera_tip, input.T_camera_tip_desired);
    const servo_test::PoseError after = servo_test::pose_error(tip, input.T_camera_tip_desired);
    EXPECT_NEAR(after.trans_mm, (1.0 - gain) * before.trans_mm, 1e-9) << "gain " << gain;
    EXPECT_NEAR(after.rot_deg, (1.0 - gain) * before.rot_deg, 1e-7) << "gain " << gain;
    // On the straight line and the slerp between the current tip and the waypoint.
    EXPECT_TRUE(tip.isApprox(endoscan::scan::interpolate_pose(input.T_camera_tip,
                                                              input.T_camera_tip_desired, gain),
                             1e-12));
  }
}

TEST(ServoLaw, ModesParseAndPrint) {
  EXPECT_EQ(endoscan::scan::parse_servo_mode("vs"), ServoMode::kVisual);
  EXPECT_EQ(endoscan::scan::parse_servo_mode("km"), ServoMode::kKinematic);
  EXPECT_FALSE(endoscan::scan::parse_servo_mode("VS ").has_value());
  EXPECT_STREQ(endoscan::scan::to_string(ServoMode::kKinematic), "km");
}

}  // namespace
