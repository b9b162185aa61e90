#include "endoscan/pcle/drift_corrector.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <utility>
#include <cmath>
#include <limits>

namespace endoscan::pcle {
namespace {

double distance(cv::Point2d a, cv::Point2d b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

DriftCorrector::DriftCorrector(const DriftCorrectorOptions& options) : options_(options) {}

void DriftCorrector::reset() { keyframes_.clear(); }

int DriftCorrector::nearest(cv::Point2d position_px, std::int64_t max_index,
                            double* best_distance) const {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < keyframes_.size(); ++i) {
    const double d = distance(keyframes_[i].position_px, position_px);
    if (keyframes_[i].index <= max_index && d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  *best_distance = best_d;
  return best;
}

void DriftCorrector::maybe_add(const PreparedFrame& frame, cv::Point2d position_px,
                               std::int64_t index) {
  double d = 0.0;
  const int near = nearest(position_px, std::numeric_limits<std::int64_t>::max(), &d);
  if ((near >= 0 && d < options_.keyframe_spacing_px) ||
      keyframes_.size() >= options_.max_keyframes) {
    return;
  }
  // Deep copies: the caller's buffers are reused for the next frame.
  PreparedFrame copy{frame.full.clone(), {}};
  cv::pyrDown(copy.full, copy.half);  // kept: relocalise() searches keyframes coarsely
  keyframes_.push_back({std::move(copy), position_px, index});
}

DriftObservation DriftCorrector::observe(const FrameRegistrar& registrar,
                                         const PreparedFrame& frame, cv::Point2d position_px,
                                         std::int64_t frame_index) {
  DriftObservation obs;
  const int every = std::max(1, options_.check_every_frames);
  double d = 0.0;
  const int k = frame_index % every == 0
                    ? nearest(position_px, frame_index - options_.min_age_frames, &d)
                    : -1;
  if (k >= 0 && d <= options_.max_offset_px) {
    const Keyframe& key = keyframes_[static_cast<std::size_t>(k)];
    // Drift is small (max_correction_px): the fine search, which follows its peak, covers it.
    const PairMatch m = registrar.match(frame, key.frame, position_px - key.position_px, 0);
    const cv::Point2d error = key.position_px + m.offset_px - position_px;
    if (registrar.confident(m) && m.ncc >= options_.min_ncc &&
        std::hypot(error.x, error.y) <= options_.max_correction_px) {
      obs = {true, error * options_.gain, position_px, m.ncc, k};
    }
  }
  maybe_add(frame, position_px + obs.correction_px, frame_index);
  return obs;
}

DriftObservation DriftCorrector::relocalise(const FrameRegistrar& registrar,
                                            const PreparedFrame& frame, cv::Point2d guess_px,
                                            int search_px) const {
  DriftObservation best;
  for (std::size_t i = 0; i < keyframes_.size(); ++i) {
    const Keyframe& key = keyframes_[i];
    if (distance(key.position_px, guess_px) > options_.max_offset_px) {
      continue;
    }
    const PairMatch m = registrar.match(frame, key.frame, guess_px - key.position_px, search_px);
    if (registrar.confident(m) && m.ncc >= options_.min_ncc && m.ncc > best.ncc) {
      best = {true, {}, key.position_px + m.offset_px, m.ncc, static_cast<int>(i)};
    }
  }
  return best;
}

}  // namespace endoscan::pcle
