#include "endoscan/pcle/mosaicker.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <utility>

namespace endoscan::pcle {
namespace {

MosaicCanvasOptions canvas_options(const MosaickerOptions& options) {
  MosaicCanvasOptions c = options.canvas;
  c.frame_width_px = options.frame_width_px;
  c.frame_height_px = options.frame_height_px;
  c.fov_um = options.fov_um;
  return c;
}

double norm(cv::Point2d p) { return std::hypot(p.x, p.y); }

}  // namespace

const char* to_string(MosaicStatus status) {
  switch (status) {
    case MosaicStatus::kOk: return "ok";
    case MosaicStatus::kFirstFrame: return "first_frame";
    case MosaicStatus::kRelocalised: return "relocalised";
    case MosaicStatus::kPlaced: return "placed";
    case MosaicStatus::kBadInput: return "bad_input";
    case MosaicStatus::kDark: return "dark";
    case MosaicStatus::kLowTexture: return "low_texture";
    case MosaicStatus::kLowConfidence: return "low_confidence";
    case MosaicStatus::kJump: return "jump";
  }
  return "unknown";
}

Mosaicker::Mosaicker(const MosaickerOptions& options)
    : options_(options),
      core_(options.core),
      registrar_(options.registrar),
      canvas_(canvas_options(options)),
      drift_(options.drift) {
  reset();
}

void Mosaicker::reset() {
  canvas_.clear();
  drift_.reset();
  history_.assign(static_cast<std::size_t>(std::max(2, options_.history_frames)), HistoryEntry{});
  next_slot_ = 0;
  last_slot_ = -1;
  reference_slot_ = -1;
  position_px_ = velocity_px_ = cv::Point2d();
  lost_ = false;
  lost_prediction_px_.reset();
  expected_px_.reset();
  estimate_missing_ = false;
  last_stamp_ns_.reset();
  drift_applied_ = false;
  tracked_frames_ = 0;
  frame_index_ = 0;
}

core::Status Mosaicker::check_input(const cv::Mat& frame) const {
  if (frame.empty()) {
    return core::Status::error("empty frame: pass a decoded pCLE image");
  }
  if (frame.type() != CV_8UC1) {
    return core::Status::error("frame type " + cv::typeToString(frame.type()) +
                               " is not CV_8UC1: convert to 8-bit grey (mono8) first");
  }
  if (frame.cols != options_.frame_width_px || frame.rows != options_.frame_height_px) {
    return core::Status::error(
        "frame is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
        ", expected " + std::to_string(options_.frame_width_px) + "x" +
        std::to_string(options_.frame_height_px) + ": set frame_width_px/height_px or resize");
  }
  return core::Status::ok();
}

MosaicStep Mosaicker::reject(MosaicStep step, MosaicStatus status, std::string message) {
  step.valid = false;
  step.status = status;
  step.message = std::move(message);
  if (status != MosaicStatus::kBadInput) {
    lost_ = true;  // the probe may move arbitrarily until the next good frame
  }
  return step;
}

MosaicStep Mosaicker::process(const cv::Mat& frame, std::int64_t stamp_ns) {
  MosaicStep step;
  step.stamp_ns = stamp_ns;
  step.frame_index = frame_index_++;
  step.x_px = position_px_.x;
  step.y_px = position_px_.y;
  if (last_stamp_ns_ && stamp_ns - *last_stamp_ns_ > options_.max_frame_gap_ns) lost_ = true;
  last_stamp_ns_ = stamp_ns;
  step = process_frame(frame, std::move(step));
  expected_px_.reset();
  lost_prediction_px_.reset();
  estimate_missing_ = false;
  return step;
}

MosaicStep Mosaicker::process_frame(const cv::Mat& frame, MosaicStep step) {
  if (const core::Status s = check_input(frame); !s) {
    return reject(step, MosaicStatus::kBadInput, s.message());
  }
  if (registrar_.is_dark(frame)) {
    return reject(step, MosaicStatus::kDark, "frame is dark (out of contact): position held");
  }
  if (const core::Status s = core_.apply(frame, core_removed_, true); !s) {
    return reject(step, MosaicStatus::kBadInput, s.message());
  }
  if (registrar_.is_textureless(core_removed_)) {
    return reject(step, MosaicStatus::kLowTexture, "no texture to register: position held");
  }
  registrar_.prepare(core_removed_, current_);
  edge_direction_ = registrar_.edge_direction(current_);
  if (last_slot_ < 0) {
    return start(step);
  }
  register_frame(step);
  return step;
}

MosaicStep Mosaicker::start(MosaicStep step) {
  position_px_ = velocity_px_ = cv::Point2d();
  tracked_frames_ = 0;
  lost_ = false;
  expected_px_.reset();  // the first frame defines the mosaic's origin
  edge_direction_.reset();
  accept(step, cv::Point2d());
  step.status = MosaicStatus::kFirstFrame;
  return step;
}

int Mosaicker::choose_reference(cv::Point2d predicted_px) const {
  int best = -1;
  double best_cost = 0.0;
  for (std::size_t i = 0; i < history_.size(); ++i) {
    if (!history_[i].used) {
      continue;
    }
    const double d = norm(history_[i].position_px - predicted_px);
    if (d > options_.reference_max_px) {
      continue;
    }
    // Any frame beyond reference_min_px beats every nearer one; then nearest the target.
    const double cost = d >= options_.reference_min_px
                            ? std::abs(d - options_.reference_target_px)
                            : 1e6 - d;
    if (best < 0 || cost < best_cost) {
      best = static_cast<int>(i);
      best_cost = cost;
    }
  }
  return best;
}

int Mosaicker::sticky_reference(cv::Point2d predicted_px) const {
  if (reference_slot_ < 0 || lost_) {
    return -1;
  }
  const HistoryEntry& h = history_[static_cast<std::size_t>(reference_slot_)];
  const double d = norm(h.position_px - predicted_px);
  return h.used && d >= options_.reference_min_px && d <= options_.reference_max_px
             ? reference_slot_
             : -1;
}

bool Mosaicker::register_frame(MosaicStep& step) {
  // The outside estimate says the probe left the held position's search: a match there would
  // be a false one.
  if (lost_ && lost_prediction_px_) return register_at_prediction(step);
  if (lost_ && estimate_missing_) {
    step = reject(step, MosaicStatus::kLowConfidence,
                  "after a gap, without the outside estimate that would check it: position held");
    return false;
  }
  const cv::Point2d predicted = position_px_ + (lost_ ? cv::Point2d() : velocity_px_);
  int ref = sticky_reference(predicted);
  if (ref < 0) {
    ref = choose_reference(predicted);
  }
  if (ref < 0) {
    ref = last_slot_;
  }
  reference_slot_ = ref;
  const HistoryEntry& reference = history_[static_cast<std::size_t>(ref)];
  const cv::Point2d expected = predicted - reference.position_px;
  // While tracking, the constant-velocity prediction is within a pixel or two: the fine
  // search alone (it follows a peak off its border) is faster and cannot be lured by a
  // half-resolution peak of the fixed pattern. The coarse search is the fallback.
  PairMatch m;
  if (!lost_ && tracked_frames_ >= 2) {
    m = registrar_.match(current_, reference.frame, expected, 0);
  }
  if (!registrar_.confident(m)) {
    m = registrar_.match(current_, reference.frame, expected,
                         lost_ ? options_.lost_search_px : -1);
  }
  if (!registrar_.confident(m) || (lost_ && !confident_after_gap(m))) {
    if (lost_ && options_.drift_correction) {
      const DriftObservation found =
          drift_.relocalise(registrar_, current_, position_px_, options_.lost_search_px);
      if (found.matched) {
        step.ncc = found.ncc;
        accept(step, found.position_px);
        if (step.status == MosaicStatus::kOk) step.status = MosaicStatus::kRelocalised;
        return true;
      }
    }
    step = reject(step, MosaicStatus::kLowConfidence,
                  "registration not confident (ncc " + std::to_string(m.ncc) +
                      "): position held, the next frame is searched wider");
    step.ncc = m.ncc;
    return false;
  }
  const cv::Point2d position = reference.position_px + m.offset_px;
  if (!lost_ && norm(position - predicted) > options_.max_shift_px) {
    step = reject(step, MosaicStatus::kJump, "shift beyond max_shift_px: position held");
    return false;
  }
  step.ncc = m.ncc;
  accept(step, position);
  return true;
}

bool Mosaicker::confident_after_gap(const PairMatch& m) const {
  return registrar_.confident(m) && m.ncc >= options_.lost_min_ncc;
}

// Around the outside estimate, against the recent frames near it, then the keyframes; else
// placed there. A gap the probe crossed more than a field
// of view in leaves nothing near the held position to register against.
bool Mosaicker::register_at_prediction(MosaicStep& step) {
  const cv::Point2d predicted = *lost_prediction_px_;
  const int ref = choose_reference(predicted);
  if (ref >= 0) {
    const HistoryEntry& reference = history_[static_cast<std::size_t>(ref)];
    const PairMatch m =
        registrar_.match(current_, reference.frame, predicted - reference.position_px, options_.lost_search_px);
    if (confident_after_gap(m)) {
      reference_slot_ = ref;
      step.ncc = m.ncc;
      accept(step, reference.position_px + m.offset_px);
      return true;
    }
  }
  if (options_.drift_correction) {
    const DriftObservation found = drift_.relocalise(registrar_, current_, predicted, options_.lost_search_px);
    if (found.matched) {
      step.ncc = found.ncc;
      accept(step, found.position_px);
      if (step.status == MosaicStatus::kOk) step.status = MosaicStatus::kRelocalised;
      return true;
    }
  }
  step.ncc = 0.0;
  accept(step, predicted);
  step.status = MosaicStatus::kPlaced;
  step.message = "placed at the outside estimate: nothing registered across the gap";
  return true;
}

cv::Point2d Mosaicker::close_loop(MosaicStep& step, cv::Point2d position_px) {
  if (!options_.drift_correction) {
    return {};
  }
  const DriftObservation obs = drift_.observe(registrar_, current_, position_px, step.frame_index);
  if (!obs.matched) {
    return {};
  }
  for (HistoryEntry& h : history_) {
    h.position_px += obs.correction_px;  // later offsets build on corrected references
  }
  step.loop_closure = true;
  drift_applied_ = true;
  return obs.correction_px;
}

// The recent frames move with the current one, as for a loop closure, so that the next
// registration against them keeps the pull.
cv::Point2d Mosaicker::pull_toward_estimate(cv::Point2d position_px, bool overruled) {
  if (!expected_px_ || overruled || options_.estimate_pull <= 0.0) return {};
  const cv::Point2d pull = (*expected_px_ - position_px) * options_.estimate_pull;
  for (HistoryEntry& h : history_) h.position_px += pull;
  return pull;
}

// On a lone edge registration measures the shift across it only; along it the frame takes
// the outside estimate's position, or the constant-velocity motion while tracking.
cv::Point2d Mosaicker::across_edge_only(cv::Point2d position_px) const {
  if (!edge_direction_) return position_px;
  std::optional<cv::Point2d> along_from;
  if (expected_px_) {
    along_from = expected_px_;
  } else if (!lost_ && tracked_frames_ >= 2) {
    along_from = position_px_ + velocity_px_;
  }
  if (!along_from) return position_px;
  const cv::Point2d d = *edge_direction_;
  return position_px - d * (position_px - *along_from).dot(d);
}

void Mosaicker::accept(MosaicStep& step, cv::Point2d position_px) {
  const bool overruled = expected_px_ && norm(position_px - *expected_px_) > expected_gate_px_;
  const double disagreement_px = overruled ? norm(position_px - *expected_px_) : 0.0;
  position_px = overruled ? *expected_px_ : across_edge_only(position_px);
  const bool restart = lost_ || overruled;  // no motion to predict from
  // The increment is what registration measured; a loop closure or the estimate's pull moves
  // the position only.
  const cv::Point2d increment = position_px - position_px_;
  const cv::Point2d position = position_px + close_loop(step, position_px) + pull_toward_estimate(position_px, overruled);
  velocity_px_ = restart ? cv::Point2d() : increment;
  tracked_frames_ = restart ? 1 : tracked_frames_ + 1;
  position_px_ = position;
  canvas_.add(core_removed_, position);
  lost_ = false;
  lost_prediction_px_.reset();
  step.valid = true;
  step.status = MosaicStatus::kOk;
  step.message.clear();
  step.dx_px = increment.x;
  step.dy_px = increment.y;
  step.x_px = position.x;
  step.y_px = position.y;
  step.drift_corrected = drift_applied_;
  remember(position);
  if (overruled) {
    step.status = MosaicStatus::kPlaced;
    step.ncc = 0.0;
    step.message = "placed at the outside estimate: registration put it " + std::to_string(disagreement_px) +
                   " px away, beyond the estimate's gate";
  }
}

void Mosaicker::remember(cv::Point2d position_px) {
  if (last_slot_ >= 0 &&
      norm(history_[static_cast<std::size_t>(last_slot_)].position_px - position_px) <
          options_.history_step_px) {
    return;
  }
  // Swap, not copy: the oldest entry's buffers are refilled by the next frame.
  if (static_cast<int>(next_slot_) == reference_slot_) {
    reference_slot_ = -1;  // about to be overwritten
  }
  HistoryEntry& slot = history_[next_slot_];
  std::swap(current_, slot.frame);
  slot.position_px = position_px;
  slot.used = true;
  last_slot_ = static_cast<int>(next_slot_);
  next_slot_ = (next_slot_ + 1) % history_.size();
}

}  // namespace endoscan::pcle
