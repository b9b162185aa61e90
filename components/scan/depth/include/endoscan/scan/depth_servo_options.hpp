#pragma once
/// @file depth_servo_options.hpp
/// Parameters of the depth servo, with their defaults and ranges.

#include "endoscan/core/status.hpp"

namespace endoscan::scan {

/// Parameters of DepthServo. Depths are along the probe axis +z_D (deeper = positive).
struct DepthServoOptions {
  /// Peak-to-peak depth dither (um), default 15, range 4-45: the servo alternates the tip
  /// between a shallow phase held at the tissue's edge (edge_gap_um) and a deep phase this
  /// much further in, so the deep phase's indentation past first contact is about this (the
  /// mean half of it): far below the 50 um where the tissue starts to squeeze flat, and deep
  /// enough that the deep phase touches fully while the shallow one reads the edge.
  double target_indentation_um = 15;
  /// Advance speed while the frames are dark (mm/s), default 0.5, range 0.01-5.
  double approach_speed_mm_s = 0.5;
  /// Advance speed once the tissue shows but contact is not yet confirmed (mm/s), default 0.2,
  /// range 0.005-approach_speed_mm_s: the axial response spans only a few depths of field.
  double touch_speed_mm_s = 0.2;
  /// Bound on any step's speed (mm/s), default 4, range 0.05-20 (the per-frame increment is
  /// at most this times dt); it must allow the dither's commanded step, which the arm's lag
  /// makes larger than target_indentation_um (2.5x for 2-frame phases through 30 ms).
  double max_speed_mm_s = 4.0;
  /// Advance without contact after which the servo gives up: state no_contact (mm), default
  /// 1.5, range 0.05-20 (the reconstruction's offset is a few tenths of a mm).
  double max_search_mm = 1.5;
  /// FWHM of the probe's Lorentzian axial response (um), default 20, range 1-500: turns the
  /// shallow phase's dimming into the reported gap.
  double depth_of_field_um = 20.0;
  /// Standard deviation of the tip's depth jitter the servo cannot see (um), default 3, range
  /// 0-50 (the arm's, the depth being commanded by this servo alone): a frame in full
  /// contact says only that the surface is not deeper than the tip, a censored measurement
  /// read against this jitter, so the frames that do show a gap (the jitter's upper tail)
  /// do not drag the estimate deeper.
  double depth_noise_um = 3.0;
  /// Mean above the black level (DN) from which the tissue counts as seen, default 1, range
  /// 0.05-100: the first light of the axial response, ~50 um before contact.
  double detect_dn = 1.0;
  /// Frames each dither phase is held, default 2, range 1-8: the arm's lag attenuates a
  /// faster dither (a phase per 12.5 ms frame through a 30 ms lag: ~8x), a slower one tracks a
  /// moving surface more slowly; the phase's sample is its last frame before the next step
  /// reaches the arm.
  int dither_hold_frames = 2;
  /// First-order time constant of the arm's depth response (s), default 0.03 (the PSM's
  /// servo), range 0-0.5 (0: the arm goes where it is told at once).
  double arm_time_constant_s = 0.03;
  /// Frames between a frame's capture and its arrival at the servo, default 1, range 0-4 (the
  /// bridge and DDS): a command issued on a frame's arrival reaches the arm this many frame
  /// periods (plus half a control period) after the frame's capture stamp.
  int frame_delay_frames = 1;
  /// Period of the control loop that applies the increments (s), default 0.01 (100 Hz), range
  /// 0-0.1: an increment waits half of it on average.
  double control_period_s = 0.01;
  /// Gain per frame of the correction of the predicted realised depth by the arm's measured
  /// depth (when the caller gives it), default 0.2, range 0-1 (1: the measurement replaces the
  /// prediction; 0: ignored): the measurement's noise (~2 um) exceeds the model's error on an
  /// arm like the model, while a bias (backlash, calibration) settles in ~5 frames.
  double measured_gain = 0.2;
  /// Gap (um) at which the shallow phase is held, default -2, range -10-10 (negative: pressed
  /// in): 2 um past first contact the 3 um depth jitter lifts it past the 5 um contact
  /// tolerance in ~1 % of its frames; nearer 0 the servo reacts faster to a surface turning
  /// toward the probe (the frames in full contact say little) but loses contact more often.
  double edge_gap_um = -3.0;
  /// Dimming under which the shallow phase counts as in full contact, default 0.15, range
  /// 0.01-0.5: the ratio of phase samples a few frames apart varies by ~3-7 % with the texture
  /// alone, and more where the face is tilted against the tissue (its far side lifts first);
  /// a noise reading above it counts as a gap and drags the estimate deeper (on the lagged
  /// plant 0.1 let the tip reach 78 um past the surface, 0.15 keeps it under 50).
  double plateau_dimming = 0.15;
  /// Dimming (1 - shallow / deep brightness) under which a touching probe counts as in
  /// contact, default 0.3, range 0.05-0.9 (the shallow phase within ~6 um of the surface).
  double contact_dimming = 0.3;
  /// Gain of the surface estimate per dither sample, default 0.4, range 0.01-1.
  double surface_gain = 0.4;
  /// Gain of the surface's rate estimate per measured gap (a dimmed shallow sample), default
  /// 0.12, range 0-0.5: follows a surface moving under the probe (curvature, ripple, tilt)
  /// without a standing error; full-contact samples only stop a receding rate.
  double rate_gain = 0.12;
  /// Consecutive dark frames (under detect_dn) that end contact, default 3, range 1-80: the
  /// surface dropped away, search again.
  int lost_frames = 3;
  /// The deep phase's texture contrast under this fraction of the shallow phase's, both fully
  /// bright, counts as over-pressure, default 0.9, range 0.5-0.99: the tissue flattens as
  /// exp(-excess / 100 um), so 0.9 is the deep phase ~10 um past the 50 um threshold; adjacent
  /// frames in full contact agree to ~1 % sd.
  double pressure_contrast_ratio = 0.9;
  /// A bright frame's texture contrast under this fraction of the running contrast of the
  /// frames before it, twice in a row, counts as over-pressure at once (the tissue jumped into
  /// the tip), default 0.7, range 0.3-0.98: 0.7 is ~36 um past the 50 um threshold; adjacent
  /// frames agree to ~1 % and the texture changes by ~5 % a frame. The retraction then adds the
  /// excess the contrast loss says.
  double jump_contrast_ratio = 0.7;
  /// Retraction after over-pressure (um), default 40, range 5-500.
  double backoff_um = 40.0;
};

/// Ok, or an error naming the field, its value and the allowed range.
core::Status validate(const DepthServoOptions& options);

}  // namespace endoscan::scan
