#include "endoscan/pcle/core_remover.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstddef>
#include <vector>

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
      cv::GaussianBlur(raw_f_, blurred_, cv::Size(), options_.gaussian_sigma_px);
      if (learn_frame) {
        learn(blurred_);
      }
      if (flat_.empty() || learnt_frames_ < options_.flat_min_frames) {
        blurred_.copyTo(out);
        break;
      }
      cv::subtract(blurred_, dark_dn_, blurred_);
      cv::divide(blurred_, flat_, out);
      break;
  }
  return core::Status::ok();
}

void CoreRemover::learn(const cv::Mat& blurred) {
  ++learnt_frames_;
  if (mean_.empty()) {
    blurred.copyTo(mean_);
  } else {
    const int window = std::max(1, options_.flat_window_frames);
    cv::accumulateWeighted(blurred, mean_, 1.0 / std::min(learnt_frames_, window));
  }
  // Rebuild often while the estimate is young, then every flat_update_every frames.
  const int every = std::max(1, options_.flat_update_every);
  if (learnt_frames_ <= every || learnt_frames_ % every == 0) {
    rebuild_flat();
  }
}

double CoreRemover::estimate_dark() const {
  if (options_.dark_level_dn >= 0.0) {
    return options_.dark_level_dn;
  }
  std::vector<float> values(mean_.begin<float>(), mean_.end<float>());
  const auto rank = static_cast<std::ptrdiff_t>(
      std::clamp(options_.dark_percentile, 0.0, 100.0) / 100.0 * (values.size() - 1));
  std::nth_element(values.begin(), values.begin() + rank, values.end());
  return values[static_cast<std::size_t>(rank)];
}

void CoreRemover::rebuild_flat() {
  dark_dn_ = static_cast<float>(estimate_dark());
  cv::subtract(mean_, dark_dn_, scratch_);
  cv::Mat low;
  if (options_.flat_highpass_sigma_px > 0.0) {
    cv::GaussianBlur(scratch_, low, cv::Size(), options_.flat_highpass_sigma_px);
  } else {
    const cv::Mat inside = scratch_ >= options_.min_flat_signal_dn;
    low = cv::Mat(scratch_.size(), CV_32F, cv::mean(scratch_, inside));
  }
  // Outside the disc (and at its dark rim) the ratio is noise: keep those pixels unscaled.
  const cv::Mat dim = scratch_ < options_.min_flat_signal_dn;
  low.setTo(1.0F, dim);
  cv::divide(scratch_, low, flat_);
  flat_.setTo(1.0F, dim);
  cv::max(flat_, 0.2, flat_);  // a dead spot must not blow up to a bright one
}

}  // namespace endoscan::pcle
