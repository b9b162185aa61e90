// Bad options rejected naming the field; NaN and malformed measurements rejected and counted.
#include "probe_sim.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace endoscan::scan::test {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void expect_rejected(PoseFilterOptions o, const std::string& field) {
  KalmanPoseFilter f;
  const core::Status s = f.configure(o);
  ASSERT_FALSE(s) << field;
  EXPECT_NE(s.message().find(field), std::string::npos) << s.message();
}

TEST(PoseFilterBadInput, OptionsRejectedNamingTheField) {
  EXPECT_TRUE(validate_pose_filter_options({}));
  PoseFilterOptions o;
  o.accel_psd_translation = 0.0;
  expect_rejected(o, "accel_psd_translation");
  o = {};
  o.accel_psd_rotation = -1.0;
  expect_rejected(o, "accel_psd_rotation");
  o = {};
  o.camera_position_sd_m = kNaN;
  expect_rejected(o, "camera_position_sd_m");
  o = {};
  o.camera_orientation_sd_rad = 0.0;
  expect_rejected(o, "camera_orientation_sd_rad");
  o = {};
  o.pcle_position_sd_m = -2e-6;
  expect_rejected(o, "pcle_position_sd_m");
  o = {};
  o.pcle_offset_psd = 1.0;
  expect_rejected(o, "pcle_offset_psd");
  o = {};
  o.pcle_gate_sigma = -1.0;
  expect_rejected(o, "pcle_gate_sigma");
  o = {};
  o.window_s = 0.0;
  expect_rejected(o, "window_s");
  o = {};
  o.pair_tolerance_s = 0.1;
  expect_rejected(o, "pair_tolerance_s");
  o = {};
  o.max_prediction_s = 0.0;
  expect_rejected(o, "max_prediction_s");
  o = {};
  o.initial_velocity_sd_mps = 0.0;
  expect_rejected(o, "initial_velocity_sd_mps");
}

TEST(PoseFilterBadInput, RejectedOptionsLeaveTheFilterAsItWas) {
  KalmanPoseFilter f;
  PoseFilterOptions o;
  o.window_s = 1.0;
  ASSERT_TRUE(f.configure(o));
  o.window_s = -1.0;
  EXPECT_FALSE(f.configure(o));
  EXPECT_DOUBLE_EQ(f.options().window_s, 1.0);
}

TEST(PoseFilterBadInput, BadMeasurementsRejectedWithAStatus) {
  ProbeSim sim;
  KalmanPoseFilter f;
  ASSERT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  CameraPoseMeasurement cam = sim.camera_at(0.0);
  cam.position_m.y() = kNaN;
  EXPECT_FALSE(f.add_camera(cam));
  cam = sim.camera_at(0.0);
  cam.orientation = Eigen::Quaterniond(0, 0, 0, 0);
  EXPECT_FALSE(f.add_camera(cam));
  cam = sim.camera_at(0.0);
  cam.has_covariance = true;  // all zero: not positive definite
  EXPECT_FALSE(f.add_camera(cam));
  cam.covariance = Matrix6d::Identity();
  cam.covariance(0, 1) = 0.5;  // not symmetric
  EXPECT_FALSE(f.add_camera(cam));
  PcleShiftMeasurement p = sim.pcle_at(0.0);
  p.x_um = kNaN;
  EXPECT_FALSE(f.add_pcle(p));
  p = sim.pcle_at(0.0);
  p.region_id = "nowhere";
  EXPECT_FALSE(f.add_pcle(p));
  EXPECT_EQ(f.counters().rejected_invalid, 5U);
  EXPECT_EQ(f.counters().rejected_unknown_region, 1U);
  EXPECT_FALSE(f.initialized());  // none of them reached the filter
  Eigen::Isometry3d skew = Eigen::Isometry3d::Identity();
  skew.linear()(0, 1) = 0.3;
  EXPECT_FALSE(f.set_region("r2", skew));
}

TEST(PoseFilterBadInput, MeasurementCovarianceIsUsedWhenGiven) {
  ProbeSim sim;
  KalmanPoseFilter f;
  CameraPoseMeasurement cam = sim.camera_at(0.0);
  cam.has_covariance = true;
  cam.covariance = Matrix6d::Identity() * 1e-6;
  ASSERT_TRUE(f.add_camera(cam));
  PoseEstimate e;
  ASSERT_TRUE(f.estimate_at(cam.stamp_ns, &e));
  EXPECT_NEAR(e.covariance(0, 0), 1e-6, 1e-15);  // initialised from the measurement's own
  EXPECT_NEAR(e.covariance(5, 5), 1e-6, 1e-15);
}

}  // namespace
}  // namespace endoscan::scan::test
