#include "endoscan/pcle/core_remover.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace endoscan::pcle {

CoreRemover::CoreRemover(const CoreRemoverOptions& options) : options_(options) {}

void CoreRemover::reset() {
  mean_.release();
  flat_.release();
  learnt_frames_ = 0;
}

core::Status CoreRemover::apply(const cv::Mat& raw, cv::Mat& out, bool learn_frame) {
  if (raw.empty() || raw.type() != CV_8UC1) {
    return core::Status::error("CoreRemover: expected a non-empty CV_8UC1 frame; convert the "
                               "frame to 8-bit grey first");
  }
  if (!mean_.empty() && raw.size() != mean_.size()) {
    return core::Status::error("CoreRemover: frame size changed; call reset() for a new stream");
  }
  raw.convertTo(raw_f_, CV_32F);
  switch (options_.method) {
    case CoreRemovalMethod::kNone:
      raw_f_.copyTo(out);
      break;
    case CoreRemovalMethod::kGaussian:
      cv::GaussianBlur(raw_f_, out, cv::Size(), options_.gaussian_sigma_px);
      break;
    case CoreRemovalMethod::kFlatField:
      if (learn_frame) {
        learn(raw_f_);
      }
      if (flat_.empty() || learnt_frames_ < options_.flat_min_frames) {
        cv::GaussianBlur(raw_f_, out, cv::Size(), options_.gaussian_sigma_px);
        break;
      }
      cv::divide(raw_f_, flat_, raw_f_);
      cv::GaussianBlur(raw_f_, out, cv::Size(), options_.smooth_sigma_px);
      break;
  }
  return core::Status::ok();
}

void CoreRemover::learn(const cv::Mat& raw_f) {
  ++learnt_frames_;
  if (mean_.empty()) {
    raw_f.copyTo(mean_);
  } else {
    const int window = std::max(1, options_.flat_window_frames);
    cv::accumulateWeighted(raw_f, mean_, 1.0 / std::min(learnt_frames_, window));
  }
  // Rebuild often while the estimate is young, then every flat_update_every frames.
  const int every = std::max(1, options_.flat_update_every);
  if (learnt_frames_ <= every || learnt_frames_ % every == 0) {
    rebuild_flat();
  }
}

void CoreRemover::rebuild_flat() {
  cv::Mat low;
  if (options_.flat_highpass_sigma_px > 0.0) {
    cv::GaussianBlur(mean_, low, cv::Size(), options_.flat_highpass_sigma_px);
  } else {
    const cv::Mat inside = mean_ >= options_.min_flat_signal_dn;
    low = cv::Mat(mean_.size(), CV_32F, cv::mean(mean_, inside));
    low.setTo(0.0F, ~inside);
  }
  // Outside the disc (and at its dark rim) the ratio is noise: keep those pixels unscaled.
  cv::Mat dark = low < options_.min_flat_signal_dn;
  low.setTo(1.0F, dark);
  cv::divide(mean_, low, flat_);
  flat_.setTo(1.0F, dark);
  cv::max(flat_, 0.2, flat_);  // a dead core must not blow up to a bright spot
}

}  // namespace endoscan::pcle
