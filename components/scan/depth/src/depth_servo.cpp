#include "endoscan/scan/depth_servo.hpp"

#include <algorithm>
#include <cmath>

namespace endoscan::scan {
namespace {

using core::Status;
constexpr double kUmPerMm = 1000.0;
constexpr double kMaxGapUm = 40.0;          // beyond, the deep phase has lifted off too
// The dimming-to-gap model's own error (tilt, surface slope across the field, texture), added
// to the jitter: without it a jitter-free probe would read frames in full contact as no news.
constexpr double kModelSlackUm = 3.0;
constexpr int kMaxPlateauWeight = 6;        // weight of the n-th full-contact sample in a row
constexpr double kMinContactDn = 10.0;      // confirmed contact is this many detect_dn bright
constexpr double kSqrtTwoPi = 2.5066282746310002;
constexpr double kMaxRateUmS = 1000.0;      // 1 mm/s: a surface moving faster is not followed
constexpr double kFlatDimming = 0.03;       // both phases fully bright: contrast is comparable
constexpr int kPressureSamples = 3;         // flat samples in a row that mean over-pressure
constexpr double kMinDeepDn = 1e-3;         // a deep phase darker than this says nothing
// The plateau's least pull (score): a tip far deeper than its estimate says so only by the
// absence of gaps, and the surface under a moving probe can rise 150 um/s.
constexpr double kMinPlateauScore = 0.25;
constexpr double kLiftedFraction = 0.7;     // a deep phase this much dimmer has lifted off
constexpr double kReferenceAgeS = 0.25;     // 0.25 mm of travel at 1 mm/s: texture still alike
constexpr double kSettledTimeConstants = 12.0;  // a step this many lags old has arrived
constexpr std::size_t kMaxHistory = 1024;       // steps kept settling (12 x 0.5 s at 80 Hz: 480)
constexpr double kPeriodGain = 0.2;             // of the frame interval's running mean
constexpr double kGapFactor = 1.5;              // intervals this much longer: frames were dropped
constexpr double kPressureScaleUm = 100.0;      // squeezed contrast falls as exp(-excess / this)
constexpr double kMinContrastRatio = 0.05;      // a flatter frame says no more (300 um excess)
constexpr double kBrightFraction = 0.97;        // of the running brightness: fully pressed, not lifting off
constexpr double kSteadyBrightness = 1.2;       // ... nor brightening as a dark structure leaves the view (1.1:
                                                // tissue brightening 5 % a frame, against the lagging reference)
constexpr int kCollapseFrames = 2;              // flagged frames in a row that mean over-pressure
constexpr double kReferenceGain = 0.5;          // per frame: the texture changes by ~5 % a frame

/// phi(u) / Phi(u) of the standard normal: the score of a censored observation.
double inverse_mills(double u) {
  const double phi = std::exp(-0.5 * u * u) / kSqrtTwoPi;
  const double cdf = 0.5 * std::erfc(-u / std::sqrt(2.0));
  return cdf > 1e-12 ? phi / cdf : -u;  // far left tail: phi / Phi -> -u
}

Status check_quality(const FrameQuality& q) {
  if (!std::isfinite(q.mean_dn) || q.mean_dn < 0.0 || !std::isfinite(q.contrast) || q.contrast < 0.0) {
    return Status::error("depth_servo: frame quality is not finite or negative (mean_dn, contrast)");
  }
  return Status::ok();
}

}  // namespace

const char* to_string(DepthState state) {
  switch (state) {
    case DepthState::kSearching:
      return "searching";
    case DepthState::kInContact:
      return "in_contact";
    case DepthState::kPressure:
      return "pressure";
    case DepthState::kNoContact:
      return "no_contact";
  }
  return "unknown";
}

Status DepthServo::configure(const DepthServoOptions& options) {
  if (Status s = validate(options); !s) return s;
  options_ = options;
  configured_ = true;
  reset();
  return Status::ok();
}

void DepthServo::reset() {
  state_ = DepthState::kSearching;
  offset_um_ = base_um_ = surface_um_ = surface_rate_um_s_ = search_start_um_ = 0.0;
  gap_um_ = backoff_left_um_ = 0.0;
  dithering_ = deep_phase_ = false;
  hold_count_ = dark_count_ = pressure_count_ = sample_count_ = plateau_run_ = 0;
  stamp_s_ = period_s_ = settled_um_ = reference_dn_ = reference_stamp_s_ = 0.0;
  stamped_ = false;
  contrast_ref_ = bright_ref_dn_ = model_bias_um_ = 0.0;
  collapse_count_ = 0;
  history_.clear();
  edges_.clear();
}

Status DepthServo::update(const FrameQuality& quality, double dt_s, DepthCommand* command) {
  return update(quality, dt_s, stamped_ ? stamp_s_ + dt_s : 0.0, command);
}

Status DepthServo::update(const FrameQuality& quality, double dt_s, double capture_stamp_s,
                          DepthCommand* command) {
  measured_ = false;
  return step(quality, dt_s, capture_stamp_s, command);
}

Status DepthServo::update(const FrameQuality& quality, double dt_s, double capture_stamp_s,
                          double measured_offset_mm, DepthCommand* command) {
  if (!std::isfinite(measured_offset_mm)) return Status::error("depth_servo: measured_offset_mm is not finite");
  // Per-frame input: a rejected frame leaves it set, but the next update() overwrites it.
  measured_ = true;
  measured_um_ = measured_offset_mm * kUmPerMm;
  return step(quality, dt_s, capture_stamp_s, command);
}

Status DepthServo::step(const FrameQuality& quality, double dt_s, double capture_stamp_s,
                        DepthCommand* command) {
  if (command == nullptr) return Status::error("depth_servo: no output given");
  if (!configured_) return Status::error("depth_servo: not configured");
  if (!(dt_s > 0.0 && dt_s <= 1.0)) return Status::error("depth_servo: dt_s must be in (0, 1] s");
  if (!std::isfinite(capture_stamp_s) || (stamped_ && capture_stamp_s < stamp_s_)) {
    return Status::error("depth_servo: capture_stamp_s is not finite or goes back");
  }
  if (Status s = check_quality(quality); !s) return s;
  advance_clock(dt_s, capture_stamp_s);
  if (measured_) correct_model();
  switch (state_) {
    case DepthState::kSearching:
      search_step(quality, dt_s);
      break;
    case DepthState::kInContact:
      contact_step(quality, dt_s);
      break;
    case DepthState::kPressure:
      pressure_step(dt_s);
      break;
    case DepthState::kNoContact:
      break;
  }
  const double phase_um = dithering_ ? (deep_phase_ ? command_dither_um() : -command_dither_um()) : 0.0;
  const double bound_um = options_.max_speed_mm_s * kUmPerMm * dt_s;
  const double step_um = std::clamp(base_um_ + phase_um - offset_um_, -bound_um, bound_um);
  offset_um_ += step_um;
  record_step(step_um);
  *command = {step_um / kUmPerMm, offset_um_ / kUmPerMm, gap_um_, surface_um_ / kUmPerMm, state_};
  return Status::ok();
}

// Dark: advance at the approach speed. Light: dither and advance at the touch speed until the
// dimming confirms contact (the Lorentzian's edge, with the deep phase clearly bright).
void DepthServo::search_step(const FrameQuality& quality, double dt_s) {
  if (base_um_ - search_start_um_ >= options_.max_search_mm * kUmPerMm) {
    state_ = DepthState::kNoContact;
    dithering_ = false;
    base_um_ = offset_um_;  // stay where the tip is: never advance further
    return;
  }
  if (!dithering_) {
    if (quality.mean_dn < options_.detect_dn) {
      base_um_ += options_.approach_speed_mm_s * kUmPerMm * dt_s;
    } else {
      start_dither();
    }
    return;
  }
  if (lost(quality)) {
    // The light went again: approach on, within the same search budget.
    dithering_ = false;
    base_um_ = offset_um_;
    dark_count_ = 0;
    return;
  }
  const double touch_um = options_.touch_speed_mm_s * kUmPerMm * dt_s;
  advance_phase();
  if (!take_sample(quality) || sample_count_ < 3) {
    base_um_ += touch_um;
    return;
  }
  const double dimming_now = dimming();
  gap_um_ = gap_from_dimming_um(dimming_now);
  if (dimming_now < options_.contact_dimming && deep_dn() >= kMinContactDn * options_.detect_dn) {
    state_ = DepthState::kInContact;
    surface_um_ = shallow_um() + gap_um_;
    surface_rate_um_s_ = 0.0;
    pressure_count_ = 0;
    hold_base();
    return;
  }
  base_um_ += touch_um;
}

void DepthServo::contact_step(const FrameQuality& quality, double dt_s) {
  if (lost(quality)) {
    // The surface dropped away: search again from here, the search budget anew.
    start_search();
    search_step(quality, dt_s);
    return;
  }
  if (contrast_collapsed(quality)) {
    // The tissue jumped into the tip: back off past the excess the contrast loss says.
    const double ratio = std::max(quality.contrast / contrast_ref_, kMinContrastRatio);
    const double excess_um = -kPressureScaleUm * std::log(ratio);
    enter_pressure(options_.backoff_um + excess_um, dt_s);
    return;
  }
  surface_um_ += surface_rate_um_s_ * dt_s;
  advance_phase();
  if (take_sample(quality) && sample_count_ == 3) {
    if (over_pressure()) {
      enter_pressure(options_.backoff_um, dt_s);
      return;
    }
    track_surface(period_s_ * options_.dither_hold_frames);
  }
  hold_base();
}

void DepthServo::enter_pressure(double backoff_um, double dt_s) {
  state_ = DepthState::kPressure;
  backoff_left_um_ = backoff_um;
  dithering_ = false;
  base_um_ = offset_um_;
  pressure_step(dt_s);
}

// A bright frame whose texture contrast fell well under the running contrast of the frames
// before it (adjacent frames agree to ~1 %), twice in a row: the tissue is squeezed now, which
// the phase triple would say only several frames later. Squeezing flattens the texture at the
// same brightness; ink, a hole or a vessel coming into or out of the view moves the brightness
// with the contrast, so only a frame as bright as the running brightness is flagged. The
// reference follows the texture along the line from the frames that are not flagged.
bool DepthServo::contrast_collapsed(const FrameQuality& quality) {
  const bool first = contrast_ref_ <= 0.0;
  const bool steady = !first && quality.mean_dn >= kBrightFraction * bright_ref_dn_ &&
                      quality.mean_dn <= kSteadyBrightness * bright_ref_dn_;
  if (steady && quality.contrast < options_.jump_contrast_ratio * contrast_ref_) {
    return ++collapse_count_ >= kCollapseFrames;
  }
  collapse_count_ = 0;
  if (quality.mean_dn < kMinContactDn * options_.detect_dn) return false;
  contrast_ref_ = first ? quality.contrast : contrast_ref_ + kReferenceGain * (quality.contrast - contrast_ref_);
  bright_ref_dn_ = first ? quality.mean_dn : bright_ref_dn_ + kReferenceGain * (quality.mean_dn - bright_ref_dn_);
  return false;
}

void DepthServo::pressure_step(double dt_s) {
  const double step_um = std::min(backoff_left_um_, options_.max_speed_mm_s * kUmPerMm * dt_s);
  backoff_left_um_ -= step_um;
  base_um_ -= step_um;
  if (backoff_left_um_ <= 0.0) {
    state_ = DepthState::kInContact;
    surface_um_ = base_um_ + model_bias_um_ - dither_um() + options_.edge_gap_um;
    surface_rate_um_s_ = 0.0;
    pressure_count_ = dark_count_ = 0;
    start_dither();
  }
}

void DepthServo::start_search() {
  state_ = DepthState::kSearching;
  dithering_ = false;
  base_um_ = offset_um_;
  search_start_um_ = base_um_;
  surface_rate_um_s_ = gap_um_ = 0.0;
  dark_count_ = 0;
}

// The next frame is the deep phase; the frame just taken (at the base) is no phase sample.
void DepthServo::start_dither() {
  dithering_ = true;
  deep_phase_ = true;
  hold_count_ = sample_count_ = dark_count_ = plateau_run_ = 0;
  edges_.clear();
  last_edge_s_ = stamp_s_;
  last_frame_ = PhaseSample{};
  last_frame_.stamp_s = stamp_s_;  // the frame at the base is no phase's
}

// The frame's stamp starts the servo's clock; the mean interval leaves out the gaps of dropped
// frames (it sets the delay of the commands); the steps that have arrived fold into one.
void DepthServo::advance_clock(double dt_s, double stamp_s) {
  if (!stamped_) {
    period_s_ = dt_s;
  } else if (dt_s < kGapFactor * period_s_) {
    period_s_ += kPeriodGain * (dt_s - period_s_);
  }
  stamp_s_ = stamp_s;
  stamped_ = true;
  const double settled_s = kSettledTimeConstants * options_.arm_time_constant_s;
  while (!history_.empty() &&
         (stamp_s_ - history_.front().effective_s > settled_s || history_.size() > kMaxHistory)) {
    settled_um_ += history_.front().step_um;
    history_.pop_front();
  }
}

// A command issued on this frame's arrival reaches the arm the frame delay after its capture
// plus, on average, half a control period.
double DepthServo::command_delay_s() const {
  return options_.frame_delay_frames * period_s_ + 0.5 * options_.control_period_s;
}

void DepthServo::record_step(double step_um) {
  if (step_um != 0.0) history_.push_back({stamp_s_ + command_delay_s(), step_um});
}

// The arm's first-order response to the steps that reached it by `stamp_s`.
double DepthServo::realised_um(double stamp_s) const {
  double depth_um = settled_um_;
  for (const CommandStep& step : history_) {
    const double age_s = stamp_s - step.effective_s;
    if (age_s <= 0.0) continue;
    const double tau_s = options_.arm_time_constant_s;
    depth_um += step.step_um * (tau_s > 0.0 ? -std::expm1(-age_s / tau_s) : 1.0);
  }
  return depth_um;
}

// Where the current frame was taken: predicted from the command history, corrected by the
// arm's measurements when the caller gives them.
double DepthServo::frame_depth_um() const { return realised_um(stamp_s_) + model_bias_um_; }

// The arm's measurement against the model's prediction for the same instant: their difference
// (backlash, a lag unlike the model's, a missed control step) is low-passed, the measurement's
// own noise (~2 um) being larger than the model's error on a well-modelled arm.
void DepthServo::correct_model() {
  const double error_um = measured_um_ - realised_um(stamp_s_);
  model_bias_um_ += options_.measured_gain * (error_um - model_bias_um_);
}

// Every dither_hold_frames arrivals the commanded phase flips; the step reaches the arm a
// command delay after this frame's stamp.
void DepthServo::advance_phase() {
  if (++hold_count_ < options_.dither_hold_frames) return;
  hold_count_ = 0;
  edges_.push_back({stamp_s_ + command_delay_s(), deep_phase_});
  deep_phase_ = !deep_phase_;
}

// A phase's sample is its last frame taken before the next phase's step reaches the arm: the
// deepest (or shallowest) the lag lets it get. When that frame was dropped, the phase's latest
// frame that did arrive stands in (at its own depth); a phase without any frame starts the
// triple again. True when a sample was taken.
bool DepthServo::take_sample(const FrameQuality& quality) {
  bool taken = false;
  while (!edges_.empty() && stamp_s_ > edges_.front().effective_s) {
    const PhaseEdge edge = edges_.front();
    edges_.pop_front();
    if (last_frame_.stamp_s > last_edge_s_ && last_frame_.stamp_s <= edge.effective_s) {
      last_frame_.deep = edge.ended_deep;
      push_sample(last_frame_);
      taken = true;
    } else {
      sample_count_ = 0;  // the triple would span the texture of twice as many frames
    }
    last_edge_s_ = edge.effective_s;
  }
  const PhaseSample frame{quality.mean_dn, quality.contrast, frame_depth_um(), stamp_s_, false};
  last_frame_ = frame;
  if (edges_.empty() || stamp_s_ + period_s_ <= edges_.front().effective_s) return taken;
  last_frame_.deep = edges_.front().ended_deep;
  push_sample(last_frame_);
  last_edge_s_ = edges_.front().effective_s;
  edges_.pop_front();
  return true;
}

void DepthServo::push_sample(const PhaseSample& sample) {
  samples_[0] = samples_[1];
  samples_[1] = samples_[2];
  samples_[2] = sample;
  sample_count_ = std::min(sample_count_ + 1, 3);
}

// Shallow brightness over deep brightness, the outer two samples averaged so a texture
// brightness trend along the line cancels: 0 when both phases touch fully.
double DepthServo::dimming() const {
  if (deep_dn() < kMinDeepDn) return 1.0;
  return 1.0 - std::min(shallow_dn(), 2.0 * deep_dn()) / deep_dn();
}

double DepthServo::deep_dn() const {
  return samples_[1].deep ? samples_[1].mean_dn : 0.5 * (samples_[0].mean_dn + samples_[2].mean_dn);
}

double DepthServo::shallow_dn() const {
  return samples_[1].deep ? 0.5 * (samples_[0].mean_dn + samples_[2].mean_dn) : samples_[1].mean_dn;
}

// Where the shallow phase's frames were taken (the jitter unseen).
double DepthServo::shallow_um() const {
  return samples_[1].deep ? 0.5 * (samples_[0].offset_um + samples_[2].offset_um) : samples_[1].offset_um;
}

// An alpha-beta tracker of the surface (offset coordinates), its rate fed by the measured gaps
// only. A dimmed shallow phase measures the surface at its depth plus the gap; one in full
// contact only says the surface is not deeper than it plus the gap the ratio's noise hides: a censored measurement whose score
// -sigma phi(a) / Phi(a) (the Tobit model against the depth jitter) pulls the estimate
// shallower just enough that the dimmed frames, the jitter's upper tail, do not drag it
// deeper on average.
void DepthServo::track_surface(double dt_sample_s) {
  const double dimming_now = dimming();
  gap_um_ = gap_from_dimming_um(dimming_now);
  refresh_reference(dimming_now);
  // Both phases lifted off: their ratio understates the shallow gap; the last full-contact
  // brightness (a few frames ago, nearly the same texture) gives it.
  if (reference_fresh() && deep_dn() < kLiftedFraction * reference_dn_) {
    gap_um_ = std::max(gap_um_, gap_from_dimming_um(1.0 - shallow_dn() / reference_dn_));
  }
  // The triple's middle sample is older: compare with the estimate then.
  const double predicted_um = surface_um_ - surface_rate_um_s_ * (stamp_s_ - samples_[1].stamp_s);
  double residual_um = 0.0;
  if (dimming_now >= options_.plateau_dimming) {
    plateau_run_ = 0;
    residual_um = shallow_um() + std::min(gap_um_, kMaxGapUm) - predicted_um;
    // A gap: the surface is not rising into the tip, whatever the rate said.
    if (residual_um > 0.0) surface_rate_um_s_ = std::max(surface_rate_um_s_, 0.0);
  } else {
    // At the set point most shallow samples touch fully, but a long run of them grows ever
    // less likely there: the tip is deeper than it thinks (the surface turned toward the
    // probe), so each further one weighs more.
    plateau_run_ = std::min(plateau_run_ + 1, kMaxPlateauWeight);
    // Full contact: the surface is not receding from the tip, whatever the rate said.
    surface_rate_um_s_ = std::min(surface_rate_um_s_, 0.0);
    const double sigma = std::hypot(options_.depth_noise_um, kModelSlackUm);
    const double bound_um = shallow_um() + gap_from_dimming_um(options_.plateau_dimming);
    const double score = std::max(kMinPlateauScore, inverse_mills((bound_um - predicted_um) / sigma));
    residual_um = -plateau_run_ * sigma * score;
  }
  surface_um_ += options_.surface_gain * residual_um;
  // Only a measured gap says how fast the surface moves: a full-contact sample bounds its depth,
  // and its pull, turned into a rate, drove the estimate past a surface at rest (a sawtooth of
  // 6-7 um gaps on the ideal plant; on the lagged plant 86 % of frames in contact, now 91 %).
  if (dimming_now < options_.plateau_dimming) return;
  surface_rate_um_s_ = std::clamp(surface_rate_um_s_ + options_.rate_gain * residual_um / dt_sample_s,
                                  -kMaxRateUmS, kMaxRateUmS);
}

// Both phases fully bright: the deep one is the tissue's full-contact brightness here.
void DepthServo::refresh_reference(double dimming_now) {
  if (dimming_now >= options_.plateau_dimming || deep_dn() < kMinDeepDn) return;
  reference_dn_ = deep_dn();
  reference_stamp_s_ = stamp_s_;
}

bool DepthServo::reference_fresh() const {
  return reference_dn_ > kMinDeepDn && stamp_s_ - reference_stamp_s_ <= kReferenceAgeS;
}

// The dither's centre puts the shallow phase edge_gap_um short of the surface estimate, where
// the surface will be when the command has reached the arm through its delay and lag (the
// rate is that of the triple's middle sample, a phase older). The estimate is a depth the
// frames were taken at (the arm's measured depth); the command is an offset the arm is told,
// which lies the model's bias short of it (on the simulated system the tip arrives at the
// start ~0.3 mm deeper than the servo's commands alone would put it).
void DepthServo::hold_base() {
  const double sample_age_s = options_.dither_hold_frames * period_s_;
  const double lead_s = sample_age_s + command_delay_s() + options_.arm_time_constant_s;
  base_um_ = surface_um_ - model_bias_um_ + surface_rate_um_s_ * lead_s - options_.edge_gap_um + dither_um();
}

// Squeezed tissue loses contrast as exp(-excess / 100 um): past the pressure threshold the
// deep phase is flatter than the shallow one although both are equally bright. The texture
// cancels in the ratio of adjacent frames as it does for the brightness.
bool DepthServo::over_pressure() {
  const bool flat = dimming() < kFlatDimming &&
                    deep_contrast() < options_.pressure_contrast_ratio * shallow_contrast();
  pressure_count_ = flat ? pressure_count_ + 1 : 0;
  return pressure_count_ >= kPressureSamples;
}

double DepthServo::deep_contrast() const {
  const double outer = 0.5 * (samples_[0].contrast + samples_[2].contrast);
  return samples_[1].deep ? samples_[1].contrast : outer;
}

double DepthServo::shallow_contrast() const {
  const double outer = 0.5 * (samples_[0].contrast + samples_[2].contrast);
  return samples_[1].deep ? outer : samples_[1].contrast;
}

bool DepthServo::lost(const FrameQuality& quality) {
  dark_count_ = quality.mean_dn < options_.detect_dn ? dark_count_ + 1 : 0;
  return dark_count_ >= options_.lost_frames;
}

double DepthServo::dither_um() const { return 0.5 * options_.target_indentation_um; }

// A square wave of half period T through the first-order lag swings between +-(1 - a) / (1 + a)
// of its amplitude at the phase ends, a = exp(-T / tau): command that much more so the
// samples, taken at the phase ends, swing by dither_um().
double DepthServo::command_dither_um() const {
  const double tau_s = options_.arm_time_constant_s;
  if (tau_s <= 0.0) return dither_um();
  const double a = std::exp(-options_.dither_hold_frames * period_s_ / tau_s);
  return dither_um() * (1.0 + a) / (1.0 - a);
}

// Lorentzian axial response: shallow / deep = 1 / (1 + (gap / half_dof)^2).
double DepthServo::gap_from_dimming_um(double dimming) const {
  if (dimming <= 0.0) return 0.0;
  const double half_dof = 0.5 * options_.depth_of_field_um;
  return half_dof * std::sqrt(std::min(dimming, 0.99) / (1.0 - std::min(dimming, 0.99)));
}

}  // namespace endoscan::scan
