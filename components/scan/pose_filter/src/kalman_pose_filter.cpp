#include "endoscan/scan/kalman_pose_filter.hpp"

#include "endoscan/scan/euler_angles.hpp"
#include "kalman_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <utility>

namespace endoscan::scan {

using core::Status;
using model::FilterState;

struct KalmanPoseFilter::Entry {
  std::int64_t stamp_ns = 0;
  Sensor sensor = Sensor::kCamera;
  std::uint64_t arrival = 0;
  CameraPoseMeasurement camera;
  Eigen::Vector2d pcle_xy_m = Eigen::Vector2d::Zero();
  int region = -1;
  /// Averaged mode: this entry and the one before were applied as one step.
  bool paired_with_previous = false;
  /// The state after this entry's step (for the first of a pair: the state before the pair).
  FilterState after;
};

namespace {

constexpr double kSToNs = 1e9;

std::int64_t to_ns(double seconds) { return static_cast<std::int64_t>(std::llround(seconds * kSToNs)); }

bool before(std::int64_t stamp_a, int sensor_a, std::int64_t stamp_b, int sensor_b) {
  return stamp_a != stamp_b ? stamp_a < stamp_b : sensor_a < sensor_b;
}

/// A covariance the filter can use: finite, symmetric, positive definite.
bool usable_covariance(const Matrix6d& c) {
  if (!c.allFinite()) return false;
  const double scale = c.cwiseAbs().maxCoeff();
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
  return c.llt().info() == Eigen::Success;
}

Status check_camera(const CameraPoseMeasurement& m) {
  if (!m.position_m.allFinite() || !m.orientation.coeffs().allFinite()) {
    return Status::error("pose filter: camera measurement with NaN or infinite values");
  }
  const double norm = m.orientation.norm();
  if (norm < 0.9 || norm > 1.1) {
    return Status::error("pose filter: camera orientation is not a unit quaternion (norm " +
                         std::to_string(norm) + ")");
  }
  if (m.has_covariance && !usable_covariance(m.covariance)) {
    return Status::error(
        "pose filter: camera covariance is not finite, symmetric and positive definite");
  }
  return Status::ok();
}

/// The public view of a state: T_C^D, velocities and the 6x6 pose block of P.
PoseEstimate to_estimate(const FilterState& state) {
  using model::kAng;
  using model::kPos;
  PoseEstimate e;
  e.stamp_ns = state.stamp_ns;
  e.rpy_rad = state.x.segment<3>(kAng);
  e.pose = Eigen::Translation3d(state.x.segment<3>(kPos)) * quaternion_from_rpy(e.rpy_rad);
  e.velocity_mps = state.x.segment<3>(model::kVel);
  e.rpy_rate_radps = state.x.segment<3>(model::kRate);
  e.covariance.topLeftCorner<3, 3>() = state.P.block<3, 3>(kPos, kPos);
  e.covariance.topRightCorner<3, 3>() = state.P.block<3, 3>(kPos, kAng);
  e.covariance.bottomLeftCorner<3, 3>() = state.P.block<3, 3>(kAng, kPos);
  e.covariance.bottomRightCorner<3, 3>() = state.P.block<3, 3>(kAng, kAng);
  e.pcle_offset_m = state.x.segment<2>(model::kOffset);
  return e;
}

}  // namespace

KalmanPoseFilter::KalmanPoseFilter() : base_(std::make_unique<FilterState>()) {}
KalmanPoseFilter::~KalmanPoseFilter() = default;
KalmanPoseFilter::KalmanPoseFilter(KalmanPoseFilter&&) noexcept = default;
KalmanPoseFilter& KalmanPoseFilter::operator=(KalmanPoseFilter&&) noexcept = default;

KalmanPoseFilter::KalmanPoseFilter(const KalmanPoseFilter& other)
    : options_(other.options_),
      regions_(other.regions_),
      history_(other.history_),
      base_(std::make_unique<FilterState>(*other.base_)),
      newest_stamp_ns_(other.newest_stamp_ns_),
      any_accepted_(other.any_accepted_),
      arrivals_(other.arrivals_),
      counters_(other.counters_) {}

KalmanPoseFilter& KalmanPoseFilter::operator=(const KalmanPoseFilter& other) {
  if (this != &other) *this = KalmanPoseFilter(other);
  return *this;
}

Status KalmanPoseFilter::configure(const PoseFilterOptions& options) {
  if (Status s = validate_pose_filter_options(options); !s) return s;
  options_ = options;
  reset();
  return Status::ok();
}

void KalmanPoseFilter::reset() {
  history_.clear();
  base_ = std::make_unique<FilterState>();
  newest_stamp_ns_ = 0;
  any_accepted_ = false;
  arrivals_ = 0;
  counters_ = {};
}

bool KalmanPoseFilter::initialized() const {
  return history_.empty() ? base_->initialized : history_.back().after.initialized;
}

Status KalmanPoseFilter::set_region(const std::string& region_id,
                                    const Eigen::Isometry3d& T_camera_mosaic) {
  const Eigen::Matrix3d r = T_camera_mosaic.linear();
  if (!T_camera_mosaic.matrix().allFinite() ||
      (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6) {
    return Status::error("pose filter: T_C^I of region '" + region_id +
                         "' is not a finite rigid transform");
  }
  for (Region& region : regions_) {
    if (region.id == region_id) {
      region.T_camera_mosaic = T_camera_mosaic;
      return Status::ok();
    }
  }
  regions_.push_back({region_id, T_camera_mosaic});
  return Status::ok();
}

Status KalmanPoseFilter::add_camera(const CameraPoseMeasurement& m) {
  if (Status s = check_camera(m); !s) {
    ++counters_.rejected_invalid;
    return s;
  }
  Entry entry;
  entry.stamp_ns = m.stamp_ns;
  entry.sensor = Sensor::kCamera;
  entry.camera = m;
  entry.camera.orientation.normalize();
  return insert(std::move(entry));
}

Status KalmanPoseFilter::add_pcle(const PcleShiftMeasurement& m) {
  if (!m.valid) {
    ++counters_.pcle_flagged_invalid;  // out of contact or a failed match: camera only
    return Status::ok();
  }
  if (!std::isfinite(m.x_um) || !std::isfinite(m.y_um)) {
    ++counters_.rejected_invalid;
    return Status::error("pose filter: pCLE measurement with NaN or infinite position");
  }
  const auto region = std::find_if(regions_.begin(), regions_.end(),
                                   [&](const Region& r) { return r.id == m.region_id; });
  if (region == regions_.end()) {
    ++counters_.rejected_unknown_region;
    return Status::error("pose filter: pCLE measurement for region '" + m.region_id +
                         "' without T_C^I (set_region() first)");
  }
  Entry entry;
  entry.stamp_ns = m.stamp_ns;
  entry.sensor = Sensor::kPcle;
  entry.pcle_xy_m = Eigen::Vector2d(m.x_um, m.y_um) * 1e-6;
  entry.region = static_cast<int>(region - regions_.begin());
  return insert(std::move(entry));
}

Status KalmanPoseFilter::insert(Entry entry) {
  if (any_accepted_ && entry.stamp_ns < newest_stamp_ns_ - to_ns(options_.window_s)) {
    ++counters_.rejected_too_old;
    return Status::error("pose filter: measurement " +
                         std::to_string((newest_stamp_ns_ - entry.stamp_ns) / 1000000) +
                         " ms older than the newest, beyond window_s");
  }
  if (any_accepted_ && entry.stamp_ns < newest_stamp_ns_) ++counters_.late_replayed;
  ++(entry.sensor == Sensor::kCamera ? counters_.camera_accepted : counters_.pcle_accepted);
  entry.arrival = arrivals_++;
  const auto position = std::upper_bound(
      history_.begin(), history_.end(), entry, [](const Entry& a, const Entry& b) {
        return before(a.stamp_ns, static_cast<int>(a.sensor), b.stamp_ns,
                      static_cast<int>(b.sensor));
      });
  const auto index = static_cast<std::size_t>(position - history_.begin());
  newest_stamp_ns_ = any_accepted_ ? std::max(newest_stamp_ns_, entry.stamp_ns) : entry.stamp_ns;
  any_accepted_ = true;
  history_.insert(position, std::move(entry));
  replay(restart_index(index));
  prune();
  return Status::ok();
}

std::size_t KalmanPoseFilter::restart_index(std::size_t inserted) const {
  // Averaged mode pairs neighbours greedily in stamp order: the step holding the entry just
  // before the new one may now pair differently, so it is re-run too.
  if (options_.fusion != FusionMode::kAveraged || inserted == 0) return inserted;
  const std::size_t previous = inserted - 1;
  return history_[previous].paired_with_previous ? previous - 1 : previous;
}

const FilterState& KalmanPoseFilter::state_before(std::size_t index) const {
  return index == 0 ? *base_ : history_[index - 1].after;
}

void KalmanPoseFilter::replay(std::size_t from) {
  FilterState state = state_before(from);
  std::size_t i = from;
  while (i < history_.size()) {
    if (pairable(i, state)) {
      history_[i].paired_with_previous = false;
      history_[i].after = state;
      apply_pair(history_[i], history_[i + 1], state);
      history_[i + 1].paired_with_previous = true;
      history_[i + 1].after = state;
      i += 2;
    } else {
      history_[i].paired_with_previous = false;
      apply_single(history_[i], state);
      history_[i].after = state;
      ++i;
    }
  }
}

std::uint64_t KalmanPoseFilter::pcle_jumps() const {
  return history_.empty() ? base_->pcle_jumps : history_.back().after.pcle_jumps;
}

bool KalmanPoseFilter::pairable(std::size_t i, const FilterState& state) const {
  if (options_.fusion != FusionMode::kAveraged || !state.initialized ||
      i + 1 >= history_.size()) {
    return false;
  }
  const Entry& a = history_[i];
  const Entry& b = history_[i + 1];
  return a.sensor != b.sensor && b.stamp_ns - a.stamp_ns <= to_ns(options_.pair_tolerance_s);
}

void KalmanPoseFilter::apply_single(const Entry& entry, FilterState& state) const {
  if (entry.sensor == Sensor::kCamera && !state.initialized) {
    state = model::initial_state(entry.camera, options_);
    return;
  }
  if (!state.initialized) return;  // pCLE before the first camera pose: nothing to anchor it
  model::predict(state, entry.stamp_ns, options_);
  if (entry.sensor == Sensor::kCamera) {
    model::apply(state, model::correction(state, model::camera_innovation(state, entry.camera,
                                                                          options_)));
    return;
  }
  model::enter_region(state, entry.region, options_);
  const Eigen::Isometry3d& T = regions_[static_cast<std::size_t>(entry.region)].T_camera_mosaic;
  const model::Innovation<2> in = model::pcle_innovation(state, entry.pcle_xy_m, T, options_);
  if (model::beyond_gate(state, in, options_.pcle_gate_sigma)) {
    model::absorb_mosaic_jump(state, in, options_);
    return;
  }
  model::apply(state, model::correction(state, in));
}

void KalmanPoseFilter::apply_pair(const Entry& first, const Entry& second,
                                  FilterState& state) const {
  const Entry& camera = first.sensor == Sensor::kCamera ? first : second;
  const Entry& pcle = first.sensor == Sensor::kCamera ? second : first;
  // The paper's step: one prior (at the later stamp), two gains, the mean of the corrections.
  model::predict(state, second.stamp_ns, options_);
  model::enter_region(state, pcle.region, options_);
  const Eigen::Isometry3d& T = regions_[static_cast<std::size_t>(pcle.region)].T_camera_mosaic;
  const model::Correction c_c =
      model::correction(state, model::camera_innovation(state, camera.camera, options_));
  const model::Innovation<2> in = model::pcle_innovation(state, pcle.pcle_xy_m, T, options_);
  if (model::beyond_gate(state, in, options_.pcle_gate_sigma)) {
    // The mosaic jumped: the camera's correction alone, then the offset takes up the jump.
    model::apply(state, c_c);
    model::absorb_mosaic_jump(state, model::pcle_innovation(state, pcle.pcle_xy_m, T, options_), options_);
    return;
  }
  const model::Correction c_p = model::correction(state, in);
  model::apply(state, {0.5 * (c_c.dx + c_p.dx), 0.5 * (c_c.P + c_p.P)});
}

void KalmanPoseFilter::prune() {
  const std::int64_t limit = newest_stamp_ns_ - to_ns(options_.window_s);
  std::size_t drop = 0;
  while (drop < history_.size() && history_[drop].stamp_ns < limit) {
    const bool pair_starts = drop + 1 < history_.size() && history_[drop + 1].paired_with_previous;
    if (pair_starts && history_[drop + 1].stamp_ns >= limit) break;  // a step leaves whole
    drop += pair_starts ? 2 : 1;
  }
  if (drop == 0) return;
  *base_ = history_[drop - 1].after;
  history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(drop));
}

Status KalmanPoseFilter::estimate_at(std::int64_t stamp_ns, PoseEstimate* out) const {
  if (!any_accepted_) return Status::error("pose filter: no measurement yet");
  if (stamp_ns > newest_stamp_ns_ + to_ns(options_.max_prediction_s)) {
    return Status::error("pose filter: estimate requested " +
                         std::to_string((stamp_ns - newest_stamp_ns_) / 1000000) +
                         " ms after the newest measurement, beyond max_prediction_s");
  }
  const auto next = std::upper_bound(
      history_.begin(), history_.end(), stamp_ns,
      [](std::int64_t stamp, const Entry& e) { return stamp < e.stamp_ns; });
  FilterState state = state_before(static_cast<std::size_t>(next - history_.begin()));
  if (!state.initialized) return Status::error("pose filter: not initialised at that stamp");
  if (state.stamp_ns > stamp_ns) return Status::error("pose filter: stamp older than history");
  model::predict(state, stamp_ns, options_);
  *out = to_estimate(state);
  return Status::ok();
}

}  // namespace endoscan::scan
