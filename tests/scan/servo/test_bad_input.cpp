// Bad input to the servo and the follower: non-orthonormal rotations, reflections, NaN, an
// unconfigured law, options out of range, an empty path, a bad time. Each gives an error
// naming what is wrong, and no output.
#include "servo_scene.hpp"

#include "endoscan/scan/servo_law.hpp"
#include "endoscan/scan/waypoint_follower.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

namespace {

using endoscan::scan::FollowerSample;
using endoscan::scan::ServoCalibration;
using endoscan::scan::ServoInput;
using endoscan::scan::ServoLaw;
using endoscan::scan::ServoLawOptions;
using endoscan::scan::WaypointFollower;
using endoscan::scan::WaypointFollowerOptions;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Isometry3d scaled() {
  Eigen::Isometry3d T = servo_test::desired_path(1).front();
  T.linear() *= 1.01;
  return T;
}
Eigen::Isometry3d reflected() {
  Eigen::Isometry3d T = servo_test::desired_path(1).front();
  T.linear().col(2) *= -1.0;
  return T;
}
Eigen::Isometry3d with_nan() {
  Eigen::Isometry3d T = servo_test::desired_path(1).front();
  T.translation().y() = kNaN;
  return T;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

ServoLaw configured_law() {
  ServoLaw law;
  EXPECT_TRUE(law.configure(ServoLawOptions{}, servo_test::true_calibration()).is_ok());
  return law;
}

TEST(ServoBadInput, RejectsBadPosesAndLeavesTheCommandAlone) {
  const ServoLaw law = configured_law();
  const Eigen::Isometry3d good = servo_test::desired_path(1).front();
  const Eigen::Isometry3d sentinel = servo_test::make_pose(1.0, {1.0, 0.0, 0.0}, {9.0, 9.0, 9.0});
  struct Case {
    Eigen::Isometry3d pose;
    const char* problem;
  };
  for (const Case& bad : {Case{scaled(), "not orthonormal"}, Case{reflected(), "reflection"},
                          Case{with_nan(), "not finite"}}) {
    for (int field = 0; field < 3; ++field) {
      ServoInput input{good, good, good};
      Eigen::Isometry3d* target[] = {&input.T_base_effector, &input.T_camera_tip,
                                     &input.T_camera_tip_desired};
      *target[field] = bad.pose;
      Eigen::Isometry3d command = sentinel;
      const auto status = law.visual_command(input, &command);
      EXPECT_FALSE(status.is_ok());
      EXPECT_TRUE(contains(status.message(), bad.problem)) << status.message();
      EXPECT_TRUE(command.isApprox(sentinel)) << "written on error";
    }
    Eigen::Isometry3d command = sentinel;
    const auto km = law.kinematic_command(bad.pose, &command);
    EXPECT_FALSE(km.is_ok());
    EXPECT_TRUE(contains(km.message(), "T_camera_tip_desired")) << km.message();
    EXPECT_TRUE(command.isApprox(sentinel));
  }
}

TEST(ServoBadInput, RejectsABadCalibrationAndKeepsTheOldOne) {
  ServoLaw law = configured_law();
  ServoCalibration bad = servo_test::true_calibration();
  bad.T_marker_tip = with_nan();
  auto status = law.configure(ServoLawOptions{}, bad);
  EXPECT_FALSE(status.is_ok());
  EXPECT_TRUE(contains(status.message(), "T_marker_tip")) << status.message();
  bad = servo_test::true_calibration();
  bad.T_effector_marker = scaled();
  status = law.configure(ServoLawOptions{}, bad);
  EXPECT_TRUE(contains(status.message(), "T_effector_marker")) << status.message();
  bad = servo_test::true_calibration();
  bad.T_base_camera = reflected();
  status = law.configure(ServoLawOptions{}, bad);
  EXPECT_TRUE(contains(status.message(), "T_base_camera")) << status.message();
  EXPECT_TRUE(law.configured());
  EXPECT_TRUE(law.calibration().T_marker_tip.isApprox(servo_test::true_calibration().T_marker_tip));
}

TEST(ServoBadInput, RejectsAGainOutOfRange) {
  ServoLaw law;
  for (const double gain : {0.0, -0.5, 1.5, kNaN}) {
    ServoLawOptions options;
    options.gain = gain;
    const auto status = law.configure(options, servo_test::true_calibration());
    EXPECT_FALSE(status.is_ok()) << "gain " << gain;
    EXPECT_TRUE(contains(status.message(), "gain")) << status.message();
  }
  EXPECT_FALSE(law.configured());
}

TEST(ServoBadInput, AnUnconfiguredLawCommandsNothing) {
  const ServoLaw law;
  const Eigen::Isometry3d good = servo_test::desired_path(1).front();
  Eigen::Isometry3d command;
  const auto status = law.command(ServoInput{good, good, good}, &command);
  EXPECT_FALSE(status.is_ok());
  EXPECT_TRUE(contains(status.message(), "not configured")) << status.message();
  EXPECT_FALSE(law.kinematic_command(good, &command).is_ok());
  EXPECT_FALSE(configured_law().visual_command(ServoInput{good, good, good}, nullptr).is_ok());
}

TEST(ServoBadInput, FollowerRejectsBadPathsOptionsAndTimes) {
  WaypointFollower follower;
  FollowerSample sample;
  EXPECT_FALSE(follower.sample(0.0, &sample).is_ok());  // no path yet
  auto status = follower.set_path({}, WaypointFollowerOptions{});
  EXPECT_TRUE(contains(status.message(), "no waypoints")) << status.message();
  std::vector<Eigen::Isometry3d> path = servo_test::desired_path(4);
  path[2] = scaled();
  status = follower.set_path(path, WaypointFollowerOptions{});
  EXPECT_TRUE(contains(status.message(), "waypoint 2")) << status.message();
  path[2] = with_nan();
  EXPECT_FALSE(follower.set_path(path, WaypointFollowerOptions{}).is_ok());
  for (const double speed : {0.0, -1.0, 1000.0, kNaN}) {
    WaypointFollowerOptions options;
    options.speed_mm_s = speed;
    status = follower.set_path(servo_test::desired_path(4), options);
    EXPECT_TRUE(contains(status.message(), "speed_mm_s")) << status.message();
  }
  WaypointFollowerOptions options;
  options.angular_speed_deg_s = 0.0;
  status = follower.set_path(servo_test::desired_path(4), options);
  EXPECT_TRUE(contains(status.message(), "angular_speed_deg_s")) << status.message();
  EXPECT_FALSE(follower.has_path());
  ASSERT_TRUE(follower.set_path(servo_test::desired_path(4), WaypointFollowerOptions{}).is_ok());
  for (const double t : {-0.1, kNaN, std::numeric_limits<double>::infinity()}) {
    status = follower.sample(t, &sample);
    EXPECT_TRUE(contains(status.message(), "t_s")) << status.message();
  }
  EXPECT_FALSE(follower.sample(0.0, nullptr).is_ok());
}

}  // namespace
