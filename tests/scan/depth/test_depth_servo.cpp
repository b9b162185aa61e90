// The depth servo without the renderer: options validated naming the field, bad input
// rejected without side effects, and the dither loop on an ideal Lorentzian plant (a surface
// at rest, then receding and rising at 100 um/s) holding the shallow phase at the edge.
#include "endoscan/scan/depth_servo.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>

namespace {

using endoscan::scan::DepthCommand;
using endoscan::scan::DepthServo;
using endoscan::scan::DepthServoOptions;
using endoscan::scan::DepthState;
using endoscan::scan::FrameQuality;
constexpr double kDt = 1.0 / 80.0;

void expect_rejected(const std::function<void(DepthServoOptions&)>& edit, const std::string& field) {
  DepthServoOptions o;
  edit(o);
  const auto status = validate(o);
  ASSERT_FALSE(status.is_ok()) << field;
  EXPECT_NE(status.message().find(field), std::string::npos) << status.message();
  DepthServo servo;
  EXPECT_FALSE(servo.configure(o).is_ok());
  EXPECT_FALSE(servo.configured());
}

TEST(DepthServoOptions, RejectsBadValuesNamingTheField) {
  EXPECT_TRUE(validate(DepthServoOptions{}).is_ok());
  expect_rejected([](auto& o) { o.target_indentation_um = 2.0; }, "target_indentation_um");
  expect_rejected([](auto& o) { o.target_indentation_um = 60.0; }, "target_indentation_um");
  expect_rejected([](auto& o) { o.touch_speed_mm_s = 0.8; }, "touch_speed_mm_s");  // > approach
  expect_rejected([](auto& o) { o.max_search_mm = 0.0; }, "max_search_mm");
  expect_rejected([](auto& o) { o.depth_noise_um = std::nan(""); }, "depth_noise_um");
  expect_rejected([](auto& o) { o.dither_hold_frames = 0; }, "dither_hold_frames");
  expect_rejected([](auto& o) { o.edge_gap_um = 20.0; }, "edge_gap_um");
  expect_rejected([](auto& o) { o.surface_gain = 0.0; }, "surface_gain");
  expect_rejected([](auto& o) { o.lost_frames = 0; }, "lost_frames");
  expect_rejected([](auto& o) { o.pressure_contrast_ratio = 1.2; }, "pressure_contrast_ratio");
  expect_rejected([](auto& o) { o.arm_time_constant_s = -0.01; }, "arm_time_constant_s");
  expect_rejected([](auto& o) { o.frame_delay_frames = 5; }, "frame_delay_frames");
  expect_rejected([](auto& o) { o.control_period_s = 0.2; }, "control_period_s");
  expect_rejected([](auto& o) { o.plateau_dimming = 0.0; }, "plateau_dimming");
  expect_rejected([](auto& o) { o.measured_gain = 1.5; }, "measured_gain");
  expect_rejected([](auto& o) { o.jump_contrast_ratio = 1.0; }, "jump_contrast_ratio");
}

TEST(DepthServo, RejectsBadInputWithoutSideEffects) {
  DepthServo servo;
  DepthCommand command;
  const FrameQuality dark;
  EXPECT_FALSE(servo.update(dark, kDt, &command).is_ok());  // not configured
  ASSERT_TRUE(servo.configure(DepthServoOptions{}).is_ok());
  EXPECT_FALSE(servo.update(dark, kDt, nullptr).is_ok());
  EXPECT_FALSE(servo.update(dark, 0.0, &command).is_ok());
  EXPECT_FALSE(servo.update(dark, 2.0, &command).is_ok());
  FrameQuality bad;
  bad.mean_dn = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(servo.update(bad, kDt, &command).is_ok());
  bad.mean_dn = -1.0;
  EXPECT_FALSE(servo.update(bad, kDt, &command).is_ok());
  EXPECT_EQ(servo.offset_mm(), 0.0);
  EXPECT_EQ(servo.state(), DepthState::kSearching);
  ASSERT_TRUE(servo.update(dark, kDt, &command).is_ok());  // dark: advance at 0.5 mm/s
  EXPECT_NEAR(command.increment_mm, 0.5 * kDt, 1e-12);
  EXPECT_NEAR(servo.offset_mm(), command.offset_mm, 1e-15);
  EXPECT_FALSE(servo.update(dark, kDt, -1.0, &command).is_ok());  // the stamp goes back
  EXPECT_FALSE(servo.update(dark, kDt, std::nan(""), &command).is_ok());
  servo.reset();
  EXPECT_EQ(servo.offset_mm(), 0.0);
}

// Brightness 50 DN / (1 + (gap / 10 um)^2) out of contact, 50 DN in it; the surface at
// `surface_um(t)` in the servo's offset coordinates.
struct IdealPlant {
  std::function<double(double)> surface_um;
  FrameQuality frame(double offset_um, double t_s) const {
    const double gap_um = std::max(0.0, surface_um(t_s) - offset_um);
    FrameQuality q;
    q.mean_dn = 50.0 / (1.0 + gap_um * gap_um / 100.0);
    q.contrast = 0.8;
    return q;
  }
};

TEST(DepthServo, HoldsTheShallowPhaseAtTheEdgeOfAMovingSurface) {
  DepthServo servo;
  DepthServoOptions options;
  options.depth_noise_um = 0.0;  // the ideal plant has no jitter, no lag, no delay
  options.arm_time_constant_s = 0.0;
  options.frame_delay_frames = 0;
  options.control_period_s = 0.0;
  options.dither_hold_frames = 1;
  options.plateau_dimming = 0.03;
  ASSERT_TRUE(servo.configure(options).is_ok());
  // At rest for 2 s, receding at 100 um/s for 1 s, rising at 100 um/s for 1 s.
  const IdealPlant plant{[](double t) {
    return 300.0 + 100.0 * std::clamp(t - 2.0, 0.0, 1.0) - 100.0 * std::clamp(t - 3.0, 0.0, 1.0);
  }};
  DepthCommand command;
  double worst_gap_um = -1e9, deepest_um = 0.0;
  for (int k = 0; k < 320; ++k) {
    const double t = k * kDt;
    const double offset_um = servo.offset_mm() * 1e3;
    ASSERT_TRUE(servo.update(plant.frame(offset_um, t), kDt, &command).is_ok());
    if (t < 1.5) continue;
    EXPECT_EQ(command.state, DepthState::kInContact) << "frame " << k;
    worst_gap_um = std::max(worst_gap_um, plant.surface_um(t) - offset_um);
    deepest_um = std::max(deepest_um, offset_um - plant.surface_um(t));
    if (t < 2.0) {
      // At rest: the dither alternates 15 um steps around a base that cycles by a few um
      // (without jitter, frames in full contact carry no news until the base creeps back).
      EXPECT_NEAR(std::abs(command.increment_mm) * 1e3, 15.0, 4.0);
      EXPECT_NEAR(command.surface_mm * 1e3, 300.0, 8.0);
    }
  }
  std::printf("ideal plant: worst gap %.2f um, deepest %.2f um\n", worst_gap_um, deepest_um);
  EXPECT_LT(worst_gap_um, 5.0);   // every frame within the renderer's contact tolerance
  EXPECT_LT(deepest_um, 35.0);    // and never near the 50 um pressure threshold
}

}  // namespace

namespace {

// The servo's model of the arm: a step reaches it a frame (plus half a control period) after
// the stamp of the frame it answered, then rises as 1 - exp(-t / 30 ms).
TEST(DepthServo, PredictsTheRealisedDepthThroughDelayAndLag) {
  DepthServo servo;
  ASSERT_TRUE(servo.configure(DepthServoOptions{}).is_ok());  // 30 ms, 1 frame, 10 ms
  DepthCommand command;
  const FrameQuality dark;
  ASSERT_TRUE(servo.update(dark, kDt, 0.0, &command).is_ok());  // a 6.25 um step at t = 0
  const double step_um = command.increment_mm * 1e3;
  ASSERT_NEAR(step_um, 6.25, 1e-9);
  EXPECT_NEAR(servo.realised_mm(), 0.0, 1e-12);
  // At t = kDt the step is not there yet (it arrives at kDt + 5 ms); the next frame at 2 kDt
  // sees 7.5 ms of the first step's rise.
  ASSERT_TRUE(servo.update(dark, kDt, kDt, &command).is_ok());
  EXPECT_NEAR(servo.realised_mm(), 0.0, 1e-12);
  ASSERT_TRUE(servo.update(dark, kDt, 2.0 * kDt, &command).is_ok());
  EXPECT_NEAR(servo.realised_mm() * 1e3, step_um * (1.0 - std::exp(-0.0075 / 0.03)), 1e-9);
}

}  // namespace

namespace {

// The arm's measured depth corrects the prediction: a 20 um bias the model cannot know (backlash,
// calibration) is taken up at measured_gain per frame, and all of it at once with gain 1; a
// non-finite measurement is rejected without side effects. Dark frames: the commands do not
// depend on the depths, so a servo without measurements predicts the same arm.
TEST(DepthServo, MeasuredDepthCorrectsThePredictedRealisedDepth) {
  DepthServo predicted, measured, replaced;
  ASSERT_TRUE(predicted.configure(DepthServoOptions{}).is_ok());
  ASSERT_TRUE(measured.configure(DepthServoOptions{}).is_ok());  // measured_gain 0.2
  DepthServoOptions replace_options;
  replace_options.measured_gain = 1.0;
  ASSERT_TRUE(replaced.configure(replace_options).is_ok());
  DepthCommand command;
  const FrameQuality dark;
  constexpr double kBiasMm = 0.02;
  double truth_mm = 0.0;
  for (int k = 0; k < 40; ++k) {
    const double stamp_s = k * kDt;
    ASSERT_TRUE(predicted.update(dark, kDt, stamp_s, &command).is_ok());
    truth_mm = predicted.realised_mm() + kBiasMm;
    ASSERT_TRUE(measured.update(dark, kDt, stamp_s, truth_mm, &command).is_ok());
    ASSERT_TRUE(replaced.update(dark, kDt, stamp_s, truth_mm, &command).is_ok());
    EXPECT_NEAR(replaced.realised_mm(), truth_mm, 1e-12) << "frame " << k;
    if (k == 0) {
      EXPECT_NEAR((measured.realised_mm() - predicted.realised_mm()) * 1e3, 4.0, 1e-9);  // 0.2 x 20 um
    }
  }
  EXPECT_NEAR(measured.realised_mm(), truth_mm, 1e-5);  // 0.8^40 of 20 um left
  EXPECT_NEAR(measured.offset_mm(), predicted.offset_mm(), 1e-12);
  const double offset_mm = measured.offset_mm();
  EXPECT_FALSE(measured.update(dark, kDt, 40 * kDt, std::nan(""), &command).is_ok());
  EXPECT_EQ(measured.offset_mm(), offset_mm);
}

}  // namespace
