#pragma once
/// @file depth_loop.hpp
/// The closed loop of the depth-servo tests, as the visual servo runs it on the simulated arm:
/// the servo's increments add up until the next 100 Hz control step, which moves the arm's
/// setpoint along z_D; the arm follows through a first-order lag (30 ms) and a rate limit; the
/// pCLE renders each 80 Hz frame at the tip's true (lagged) depth at its capture time, while
/// the tip moves along a line; frames reach the servo a frame late, with their capture stamp,
/// and 10 % never arrive. The ideal plant (ideal_plant()) applies each increment at once.

#include "depth_scene.hpp"

#include "endoscan/scan/depth_servo.hpp"
#include "endoscan/scan/frame_quality.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>

namespace depth_test {

struct LoopSetup {
  double x_m = 0.006, y_m = 0.002;   ///< line start on the phantom (curved, rippled, sloped)
  double tilt_rad = 0.05;            ///< z_D off the start normal (~3 degrees)
  double standoff_m = 0.0005;        ///< the reconstruction's offset: start 0.5 mm above
  double line_m = 0.002;             ///< out and back along the tangent line
  double lateral_mps = 0.001;
  double noise_um = 3.0;             ///< white depth jitter per frame (the arm's, unseen)
  double drop_m = 0.0;               ///< the surface drops away by this (negative: rises) ...
  double drop_at_m = 0.0015;         ///< ... once the tip has travelled this far
  double rate_hz = 80.0;
  std::uint32_t seed = 5;
  int frames = 0;                    ///< 0: out and back
  double control_hz = 100.0;         ///< 0: each increment applied on arrival
  double control_phase_s = 0.0037;   ///< the control loop's first step (not synchronised)
  double arm_time_constant_s = 0.03; ///< the PSM's first-order servo lag (0: none)
  double arm_rate_limit_mps = 0.2;   ///< insertion joint
  int delay_frames = 1;              ///< frames between capture and arrival at the servo
  double drop_fraction = 0.1;        ///< frames that never arrive
  /// The arm's measured insertion at each frame's capture (its lagged true depth, without the
  /// unseen jitter) given to the servo, with this noise (um); negative: not given, the servo
  /// predicts it from its commands.
  double measured_noise_um = 2.0;
  /// The arm still finishing its approach when the servo starts (as the simulated system's arm
  /// does when the local scan begins): its setpoint moves this much deeper, at an even speed
  /// over approach_s, by no command of the servo's. The tip and its measured depth both move.
  double approach_m = 0.0;
  double approach_s = 0.1;
  bool grid = false;                 ///< the grid phantom's texture instead of the kidney's
  double heading_rad = 0.0;          ///< the line's direction on the tangent plane (from +x)
};

/// The plant of the previous tests: the tip where the servo says, each frame.
inline LoopSetup ideal_plant(LoopSetup setup) {
  setup.control_hz = 0.0;
  setup.arm_time_constant_s = 0.0;
  setup.delay_frames = 0;
  setup.drop_fraction = 0.0;
  return setup;
}

/// The arm's depth along z_D: the setpoint moves at control steps, the tip follows.
class LaggedArm {
 public:
  explicit LaggedArm(const LoopSetup& setup) : setup_(setup) {}
  /// The tip at `t_s` (not before the last call), the control steps up to then applied.
  double depth_at(double t_s) {
    while (setup_.control_hz > 0.0 && next_step_s_ <= t_s) {
      follow(next_step_s_);
      setpoint_m_ += pending_m_;
      pending_m_ = 0.0;
      next_step_s_ += 1.0 / setup_.control_hz;
    }
    follow(t_s);
    return depth_m_;
  }
  void command(double increment_m) {
    pending_m_ += increment_m;
    if (setup_.control_hz > 0.0) return;
    setpoint_m_ += pending_m_;
    pending_m_ = 0.0;
    follow(t_s_);
  }

 private:
  void follow(double t_s) {
    const double dt = t_s - t_s_;
    const double tau = setup_.arm_time_constant_s;
    const double setpoint_m = setpoint_m_ + setup_.approach_m * std::min(1.0, t_s / setup_.approach_s);
    const double target = tau > 0.0 ? setpoint_m + (depth_m_ - setpoint_m) * std::exp(-dt / tau) : setpoint_m;
    const double bound = tau > 0.0 ? setup_.arm_rate_limit_mps * dt : 1e9;
    depth_m_ += std::clamp(target - depth_m_, -bound, bound);
    t_s_ = t_s;
  }

  LoopSetup setup_;
  double setpoint_m_ = 0.0, pending_m_ = 0.0, depth_m_ = 0.0, t_s_ = 0.0;
  double next_step_s_ = setup_.control_phase_s;
};

/// A frame on its way to the servo.
struct SentFrame {
  endoscan::scan::FrameQuality quality;
  double stamp_s = 0.0;
  bool lost = false;
  double measured_offset_mm = 0.0;  ///< the arm's measured depth at the capture
};

struct LoopResult {
  int frames = 0;
  int first_contact_frame = -1;      ///< renderer truth
  int contact_frames = 0;            ///< in contact after the first contact
  int counted_frames = 0;
  double indentation_mean_um = 0.0;  ///< over in-contact frames (tip past the surface, >= 0)
  double indentation_max_um = 0.0;
  int refound_frame = -1;            ///< first contact after the drop
  int drop_frame = -1;
  double max_offset_mm = 0.0;
  bool pressure_seen = false;        ///< the servo reported kPressure
  int relieved_frame = -1;           ///< first frame after the drop indented under 50 um
  double indentation_max_before_drop_um = 0.0;
  endoscan::scan::DepthState final_state = endoscan::scan::DepthState::kSearching;
  bool errors = false;
};

inline double lateral_at(const LoopSetup& s, double t_s) {
  const double travel = s.lateral_mps * t_s;
  return travel <= s.line_m ? travel : std::max(0.0, 2.0 * s.line_m - travel);
}

inline LoopResult run_loop(const LoopSetup& setup, endoscan::scan::DepthServo& servo,
                           const endoscan::sim::Surface& surface) {
  endoscan::sim::PcleRenderer renderer({}, surface, setup.grid ? grid_texture() : phantom_texture());
  const ProbeLine line(surface, setup.x_m, setup.y_m, setup.tilt_rad, setup.standoff_m, setup.heading_rad);
  std::mt19937 rng(setup.seed);
  std::normal_distribution<double> jitter(0.0, setup.noise_um * 1e-6);
  const double dt = 1.0 / setup.rate_hz;
  const int frames = setup.frames > 0 ? setup.frames
                                      : static_cast<int>(2.0 * setup.line_m / setup.lateral_mps / dt);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  // Its own generator: the jitter and the drops stay those of the runs without measurement.
  std::mt19937 measure_rng(setup.seed + 1000U);
  std::normal_distribution<double> measure_noise(0.0, std::max(0.0, setup.measured_noise_um) * 1e-3);
  LaggedArm arm(setup);
  std::deque<SentFrame> in_flight;
  LoopResult r;
  double indentation_sum = 0.0, last_depth = 0.0, last_arrival_s = -1.0;
  cv::Mat frame;
  for (int k = 0; k < frames; ++k) {
    const double t = k * dt;
    const double s = lateral_at(setup, t);
    const bool dropped = setup.drop_m != 0.0 && setup.lateral_mps * t >= setup.drop_at_m;
    if (dropped && r.drop_frame < 0) r.drop_frame = k;
    // A drop of the surface away from the probe = the probe's line lifted by as much.
    const double arm_depth = arm.depth_at(t);
    const double depth = arm_depth + jitter(rng) - (dropped ? setup.drop_m : 0.0);
    const Pose pose = line.pose(s, depth);
    const auto truth = renderer.contact(pose);
    const double depth_rate = k > 0 ? (arm_depth - last_depth) / dt : 0.0;
    last_depth = arm_depth;
    renderer.render(pose, line.velocity(setup.lateral_mps, depth_rate), static_cast<std::uint64_t>(k), frame);
    SentFrame sent{{}, t, uniform(rng) < setup.drop_fraction, arm_depth * 1e3 + measure_noise(measure_rng)};
    r.errors |= !endoscan::scan::measure_frame_quality(frame, {}, &sent.quality).is_ok();
    in_flight.push_back(sent);
    endoscan::scan::DepthCommand command;
    command.state = servo.state();
    if (static_cast<int>(in_flight.size()) > setup.delay_frames) {
      const SentFrame arrived = in_flight.front();
      in_flight.pop_front();
      if (!arrived.lost) {
        const double dt_s = last_arrival_s < 0.0 ? dt : arrived.stamp_s - last_arrival_s;
        last_arrival_s = arrived.stamp_s;
        const endoscan::core::Status status =
            setup.measured_noise_um < 0.0
                ? servo.update(arrived.quality, dt_s, arrived.stamp_s, &command)
                : servo.update(arrived.quality, dt_s, arrived.stamp_s, arrived.measured_offset_mm, &command);
        r.errors |= !status.is_ok();
        arm.command(command.increment_mm * 1e-3);
      }
    }
    r.pressure_seen |= command.state == endoscan::scan::DepthState::kPressure;
    r.max_offset_mm = std::max(r.max_offset_mm, servo.offset_mm());
    if (truth.in_contact && r.first_contact_frame < 0) r.first_contact_frame = k;
    if (truth.in_contact && r.drop_frame >= 0 && r.refound_frame < 0) r.refound_frame = k;
    if (r.drop_frame >= 0 && r.relieved_frame < 0 && -truth.distance_um < 50.0) r.relieved_frame = k;
    if (r.first_contact_frame >= 0) {
      ++r.counted_frames;
      if (truth.in_contact) ++r.contact_frames;
      const double indentation = std::max(0.0, -truth.distance_um);
      indentation_sum += truth.in_contact ? indentation : 0.0;
      r.indentation_max_um = std::max(r.indentation_max_um, indentation);
      if (r.drop_frame < 0) r.indentation_max_before_drop_um = r.indentation_max_um;
    }
  }
  r.frames = frames;
  r.indentation_mean_um = r.contact_frames > 0 ? indentation_sum / r.contact_frames : 0.0;
  r.final_state = servo.state();
  return r;
}

}  // namespace depth_test
