#include "endoscan/pcle/core_remover.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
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
      blur(raw_f_, out);
      break;
    case CoreRemovalMethod::kFlatField:
      blur(raw_f_, blurred_);
      if (learn_frame) {
        learn(blurred_);
      }
      if (flat_.empty() || learnt_frames_ < options_.flat_min_frames) {
        blurred_.copyTo(out);
        break;
      }
      divide_flat(blurred_, out);
      break;
  }
  return core::Status::ok();
}

void CoreRemover::blur(const cv::Mat& in, cv::Mat& out) const {
  // +-2.5 sigma: OpenCV's default for float images (+-4 sigma) costs 40 % more for
  // weights below 2 %.
  const int k = 2 * static_cast<int>(std::ceil(2.5 * options_.gaussian_sigma_px)) + 1;
  cv::GaussianBlur(in, out, cv::Size(k, k), options_.gaussian_sigma_px);
}

void CoreRemover::divide_flat(const cv::Mat& blurred, cv::Mat& out) const {
  out.create(blurred.size(), CV_32F);
  for (int y = 0; y < blurred.rows; ++y) {
    const auto* in = blurred.ptr<float>(y);
    const auto* inv = inverse_flat_.ptr<float>(y);
    auto* o = out.ptr<float>(y);
    for (int x = 0; x < blurred.cols; ++x) {
      o[x] = (in[x] - dark_dn_) * inv[x];
    }
  }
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
  // Every 4th pixel of every 4th row: 5600 values are as good and 16 times cheaper.
  std::vector<float> values;
  values.reserve(mean_.total() / 16 + 1);
  for (int y = 0; y < mean_.rows; y += 4) {
    const auto* row = mean_.ptr<float>(y);
    for (int x = 0; x < mean_.cols; x += 4) {
      values.push_back(row[x]);
    }
  }
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  const float median = *middle;
  // The dark outside of the disc, if the frame shows one: pixels far below the median. A
  // window inside the disc has none, and its darkest pixels (between cores) are signal.
  const auto dark_end = std::partition(values.begin(), middle, [&](float v) {
    return v < static_cast<float>(options_.dark_fraction) * median;
  });
  const auto dark_count = static_cast<double>(dark_end - values.begin());
  if (dark_count < options_.min_dark_share * static_cast<double>(values.size())) {
    return 0.0;
  }
  const auto dark_middle = values.begin() + static_cast<std::ptrdiff_t>(dark_count / 2);
  std::nth_element(values.begin(), dark_middle, dark_end);
  return *dark_middle;
}

void CoreRemover::rebuild_flat() {
  dark_dn_ = static_cast<float>(estimate_dark());
  cv::subtract(mean_, dark_dn_, scratch_);
  cv::Mat low;
  if (options_.flat_highpass_sigma_px > 0.0) {
    const double sigma = options_.flat_highpass_sigma_px;
    const int k = 2 * static_cast<int>(std::ceil(2.5 * sigma)) + 1;
    cv::GaussianBlur(scratch_, low, cv::Size(k, k), sigma);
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
  cv::divide(1.0, flat_, inverse_flat_);
}

}  // namespace endoscan::pcle
