#pragma once
/// @file depth_servo.hpp
/// The depth servo: keeps the contact probe touching the tissue with a light indentation,
/// from the endomicroscope frames alone, despite the reconstruction's depth offset.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/depth_servo_options.hpp"
#include "endoscan/scan/frame_quality.hpp"

#include <deque>

namespace endoscan::scan {

/// What the servo is doing.
enum class DepthState {
  kSearching,  ///< advancing along +z_D to find the surface
  kInContact,  ///< holding the target indentation
  kPressure,   ///< over-pressure seen: backing off
  kNoContact,  ///< advanced max_search_mm without contact: gave up (no further advance)
};

const char* to_string(DepthState state);

/// One step's output.
struct DepthCommand {
  double increment_mm = 0.0;   ///< move along +z_D this frame (positive = deeper)
  double offset_mm = 0.0;      ///< all increments so far (after this one)
  double gap_um = 0.0;         ///< estimated gap of the dither's shallow phase (0 when touching)
  double surface_mm = 0.0;     ///< estimated surface depth in the offset's coordinates
  DepthState state = DepthState::kSearching;
};

/// Servos the probe depth along z_D from the endomicroscope frames alone. A frame's brightness
/// says little on its own: dark out of contact, the Lorentzian axial response's edge over the
/// last ~20-50 um, then the same picture from first contact to 50 um indentation, and the
/// tissue's own brightness varies 2x along a line. But consecutive frames overlap ~95 % at
/// 1 mm/s, so the brightness RATIO of adjacent frames is nearly texture-free. The servo
/// therefore dithers the depth by +-target_indentation_um / 2, frame by frame, and reads the
/// shallow phase's brightness against the deep phase's (the shallow frame over the mean of its
/// two deep neighbours, or the reverse, which cancels a linear texture trend): 1 while both
/// touch fully, dimmer by the Lorentzian's edge as the shallow phase lifts off. A dimmed
/// shallow phase measures the surface (its depth plus the gap); one in full contact bounds it
/// (a censored measurement against the depth jitter). An alpha-beta tracker of the surface's
/// depth and rate holds the shallow phase at edge_gap_um: every frame then touches, the deep
/// one ~target_indentation_um in, and a rising or receding surface is followed, with no
/// absolute brightness reference. Searching: advance while dark, slow down (dithering) once
/// the tissue shows, in contact once the dimming falls under contact_dimming. Dark for
/// lost_frames in contact (the surface dropped away): search again. The deep phase's contrast
/// collapsing against the shallow one's (over-pressure): back off. No contact within
/// max_search_mm: no_contact, and no further advance. The arm does not go where the servo says
/// when it says: the increments reach the joints at the next control step, a first-order servo
/// lag (arm_time_constant_s) smooths them, and each frame reaches the servo frame_delay_frames
/// after it was taken. So the servo predicts, from its own command history through that model,
/// the depth at which each frame was really taken (its capture stamp), reads the dimming between
/// realised depths, takes each phase's sample from the last frame before the next phase's step
/// reaches the arm, and commands the surface's predicted depth a lag ahead. When the caller
/// gives the arm's measured depth at each frame's capture, it corrects that prediction. A
/// frame's texture contrast collapsing against the frames before it (the tissue jumped into the
/// tip) backs off at once, by the excess the contrast loss says. Not thread-safe.
class DepthServo {
 public:
  /// Validates and takes the options, and resets. On error nothing changes.
  core::Status configure(const DepthServoOptions& options);
  bool configured() const { return configured_; }
  /// A new scan: searching from offset 0, estimates forgotten.
  void reset();

  /// One frame's step. Bad quality values (negative, not finite), dt_s outside (0, 1] or an
  /// unconfigured servo give an error and change nothing.
  core::Status update(const FrameQuality& quality, double dt_s, DepthCommand* command);
  /// The same, with the frame's capture stamp (s, any epoch, not decreasing): the depth the
  /// frame was taken at is predicted for that instant, so late or irregular frames are read at
  /// the right depth. update() without it stamps each frame dt_s after the last.
  core::Status update(const FrameQuality& quality, double dt_s, double capture_stamp_s, DepthCommand* command);
  /// The same, with the depth the arm measured at the frame's capture stamp (mm, offset
  /// coordinates: the arm's insertion along +z_D since reset(), e.g. /PSM1/measured_cp
  /// projected on the probe axis and interpolated to the stamp): the difference between it and
  /// the predicted realised depth, low-passed (measured_gain), corrects the prediction, so an
  /// arm unlike the model (backlash, another lag, a missed control step) is read at the depth
  /// it really had. A non-finite measurement gives an error and changes nothing.
  core::Status update(const FrameQuality& quality, double dt_s, double capture_stamp_s,
                      double measured_offset_mm, DepthCommand* command);

  DepthState state() const { return state_; }
  /// All increments so far, dither included (mm).
  double offset_mm() const { return offset_um_ * 1e-3; }
  /// The dither's centre (mm): offset_mm() without the dither.
  double base_mm() const { return base_um_ * 1e-3; }
  const DepthServoOptions& options() const { return options_; }
  /// The depth (mm, offset coordinates) the arm is predicted to have had at the last frame's
  /// capture stamp: the increments through the command delay and the first-order lag, plus the
  /// correction the arm's measurements gave (0 without them).
  double realised_mm() const { return frame_depth_um() * 1e-3; }

 private:
  /// One dither phase's sample: its frame brightness and whether it was the deep phase.
  struct PhaseSample {
    double mean_dn = 0.0;
    double contrast = 0.0;
    double offset_um = 0.0;  ///< where the frame was taken (the realised depth predicted)
    double stamp_s = 0.0;    ///< when
    bool deep = false;
  };
  /// A commanded step and when it reaches the arm (capture-stamp clock).
  struct CommandStep {
    double effective_s = 0.0;
    double step_um = 0.0;
  };
  /// A phase change of the dither: when it reaches the arm and the phase it ends.
  struct PhaseEdge {
    double effective_s = 0.0;
    bool ended_deep = false;
  };

  core::Status step(const FrameQuality& quality, double dt_s, double capture_stamp_s, DepthCommand* command);
  double frame_depth_um() const;
  void correct_model();
  void search_step(const FrameQuality& quality, double dt_s);
  void contact_step(const FrameQuality& quality, double dt_s);
  void pressure_step(double dt_s);
  void enter_pressure(double backoff_um, double dt_s);
  bool contrast_collapsed(const FrameQuality& quality);
  void start_search();
  void start_dither();
  bool take_sample(const FrameQuality& quality);
  void push_sample(const PhaseSample& sample);
  void advance_phase();
  void advance_clock(double dt_s, double stamp_s);
  double command_delay_s() const;
  double realised_um(double stamp_s) const;
  void record_step(double step_um);
  double dimming() const;
  double deep_dn() const;
  double shallow_dn() const;
  double shallow_um() const;
  void track_surface(double dt_sample_s);
  void hold_base();
  void refresh_reference(double dimming_now);
  bool reference_fresh() const;
  bool over_pressure();
  double deep_contrast() const;
  double shallow_contrast() const;
  bool lost(const FrameQuality& quality);
  double dither_um() const;
  double command_dither_um() const;
  double gap_from_dimming_um(double dimming) const;

  DepthServoOptions options_;
  bool configured_ = false;
  DepthState state_ = DepthState::kSearching;
  double offset_um_ = 0.0;          ///< accumulated increments (base + dither)
  double base_um_ = 0.0;            ///< the dither's centre
  double surface_um_ = 0.0;         ///< estimated surface depth (offset coordinates)
  double surface_rate_um_s_ = 0.0;  ///< its rate (positive = receding)
  double search_start_um_ = 0.0;    ///< base where the current search began
  double gap_um_ = 0.0;             ///< last estimate of the shallow phase's gap
  double backoff_left_um_ = 0.0;
  bool dithering_ = false;
  bool deep_phase_ = false;         ///< the current offset is the deep phase
  int hold_count_ = 0;              ///< frames taken in the current phase
  int dark_count_ = 0;
  int pressure_count_ = 0;
  int plateau_run_ = 0;              ///< shallow samples in full contact in a row
  PhaseSample samples_[3];          ///< the last three phase samples, oldest first
  int sample_count_ = 0;
  double reference_dn_ = 0.0;       ///< last full-contact brightness
  double contrast_ref_ = 0.0;       ///< running texture contrast of the bright frames
  double bright_ref_dn_ = 0.0;      ///< and their running brightness
  int collapse_count_ = 0;          ///< frames in a row with the contrast collapsed
  double reference_stamp_s_ = 0.0;
  double stamp_s_ = 0.0;            ///< capture stamp of the current frame
  bool stamped_ = false;            ///< a frame has been seen since reset
  bool measured_ = false;           ///< the current frame came with the arm's measured depth
  double measured_um_ = 0.0;        ///< that depth
  double model_bias_um_ = 0.0;      ///< low-passed measured minus predicted depth
  double period_s_ = 0.0;           ///< the frames' mean interval
  double settled_um_ = 0.0;         ///< the realised depth of all steps older than the history
  std::deque<CommandStep> history_; ///< steps still settling
  std::deque<PhaseEdge> edges_;     ///< phase changes whose sample is still to come
  PhaseSample last_frame_;          ///< the last frame seen while dithering
  double last_edge_s_ = 0.0;        ///< when the last phase change past reached the arm
};

}  // namespace endoscan::scan
