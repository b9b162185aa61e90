#include "endoscan/stereo/post_processor.hpp"

#include "fast_round.hpp"
#include "row_bands.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace endoscan::stereo {
namespace {

/// Half-width of the adaptive mean filter, px.
constexpr int kMeanRadius = 3;
/// Weight of a neighbour dd px away is max(0, kMeanSimilarity - |dd|).
constexpr float kMeanSimilarity = 4.0F;
/// Gap ends closer than this are averaged; otherwise the gap takes the smaller (background).
constexpr float kGapEndsSimilar = 3.0F;

bool consistent(float d, const float* other_row, int u_other, int width, float threshold) {
  if (u_other < 0 || u_other >= width) {
    return false;
  }
  const float d_other = other_row[u_other];
  return d_other >= 0.0F && std::abs(d - d_other) <= threshold;
}

/// The adaptive mean of pixel `u` of `src`, whose neighbours lie `step` floats apart, over
/// taps k in [k_lo, k_hi].
float adaptive_pixel(const float* src, int u, std::ptrdiff_t step, int k_lo, int k_hi) {
  const float d = src[u];
  if (d < 0.0F) {
    return d;
  }
  float weight_sum = 0.0F;
  float sum = 0.0F;
  for (int k = k_lo; k <= k_hi; ++k) {
    const float n = src[u + k * step];
    const float w = n < 0.0F ? 0.0F : std::max(0.0F, kMeanSimilarity - std::abs(n - d));
    weight_sum += w;
    sum += w * n;
  }
  return sum / weight_sum;  // the centre alone weighs kMeanSimilarity
}

#if CV_SIMD128
/// Four pixels from `u` whose taps all lie inside the image.
void adaptive_block(const float* src, int u, std::ptrdiff_t step, float* dst) {
  const cv::v_float32x4 d = cv::v_load(src + u);
  const cv::v_float32x4 zero = cv::v_setzero_f32();
  const cv::v_float32x4 similarity = cv::v_setall_f32(kMeanSimilarity);
  cv::v_float32x4 weight_sum = zero, sum = zero;
  for (int k = -kMeanRadius; k <= kMeanRadius; ++k) {
    const cv::v_float32x4 n = cv::v_load(src + u + k * step);
    cv::v_float32x4 w = cv::v_max(zero, similarity - cv::v_absdiff(n, d));
    w = cv::v_select(n < zero, zero, w);
    weight_sum += w;
    sum += w * n;
  }
  // Invalid centres (weight 0 from themselves) keep their value.
  cv::v_store(dst + u, cv::v_select(d < zero, d, sum / cv::v_max(weight_sum, similarity)));
}
#endif

/// One direction of the adaptive mean over rows [row_begin, row_end).
void adaptive_pass(const cv::Mat& in, cv::Mat& out, bool vertical, int row_begin, int row_end) {
  const std::ptrdiff_t row_step = static_cast<std::ptrdiff_t>(in.step1());
  for (int v = row_begin; v < row_end; ++v) {
    const auto* src = in.ptr<float>(v);
    auto* dst = out.ptr<float>(v);
    const bool rows_inside = v >= kMeanRadius && v < in.rows - kMeanRadius;
    int u = 0;
#if CV_SIMD128
    if (vertical && rows_inside) {
      for (; u + 4 <= in.cols; u += 4) {
        adaptive_block(src, u, row_step, dst);
      }
    } else if (!vertical) {
      for (; u < kMeanRadius; ++u) {
        dst[u] = adaptive_pixel(src, u, 1, -u, kMeanRadius);
      }
      for (; u + 4 + kMeanRadius <= in.cols; u += 4) {
        adaptive_block(src, u, 1, dst);
      }
    }
#endif
    for (; u < in.cols; ++u) {
      const int position = vertical ? v : u;
      const int length = vertical ? in.rows : in.cols;
      dst[u] = adaptive_pixel(src, u, vertical ? row_step : 1, std::max(-kMeanRadius, -position),
                              std::min(kMeanRadius, length - 1 - position));
    }
  }
}

}  // namespace

PostProcessor::PostProcessor(const ElasParameters& parameters, int threads)
    : parameters_(parameters), threads_(std::max(1, threads)) {}

void PostProcessor::left_right_check(cv::Mat& left, cv::Mat& right) {
  left.copyTo(left_copy_);
  right.copyTo(right_copy_);
  for_row_bands(left.rows, threads_,
                [&](int begin, int end) { check_rows(left, right, begin, end); });
}

void PostProcessor::check_rows(cv::Mat& left, cv::Mat& right, int row_begin, int row_end) const {
  const auto threshold = static_cast<float>(parameters_.lr_threshold);
  for (int v = row_begin; v < row_end; ++v) {
    const auto* left_in = left_copy_.ptr<float>(v);
    const auto* right_in = right_copy_.ptr<float>(v);
    auto* left_out = left.ptr<float>(v);
    auto* right_out = right.ptr<float>(v);
    for (int u = 0; u < left.cols; ++u) {
      const float dl = left_in[u];
      if (dl >= 0.0F && !consistent(dl, right_in, u - round_to_int(dl), left.cols, threshold)) {
        left_out[u] = kInvalid;
      }
      const float dr = right_in[u];
      if (dr >= 0.0F && !consistent(dr, left_in, u + round_to_int(dr), left.cols, threshold)) {
        right_out[u] = kInvalid;
      }
    }
  }
}

void PostProcessor::process(cv::Mat& disparity) {
  remove_speckles(disparity);
  interpolate_gaps(disparity);
  if (parameters_.filter_adaptive_mean) {
    adaptive_mean(disparity);
  }
  if (parameters_.filter_median) {
    median(disparity);
  }
}

void PostProcessor::remove_speckles(cv::Mat& disparity) {
  // cv::filterSpeckles works on integers; disparities are still integers at this stage.
  disparity.convertTo(fixed_, CV_16S);
  cv::filterSpeckles(fixed_, -1.0, parameters_.speckle_size,
                     std::floor(parameters_.speckle_sim_threshold), speckle_buffer_);
  for (int v = 0; v < disparity.rows; ++v) {
    const auto* kept = fixed_.ptr<std::int16_t>(v);
    auto* d = disparity.ptr<float>(v);
    for (int u = 0; u < disparity.cols; ++u) {
      if (kept[u] < 0) {
        d[u] = kInvalid;
      }
    }
  }
}

void PostProcessor::interpolate_gaps(cv::Mat& disparity) {
  if (parameters_.ipol_gap_width <= 0) {
    return;
  }
  interpolate_rows(disparity);
  cv::transpose(disparity, columns_);
  interpolate_rows(columns_);
  cv::transpose(columns_, disparity);
}

void PostProcessor::interpolate_rows(cv::Mat& disparity) const {
  for_row_bands(disparity.rows, threads_,
                [&](int begin, int end) { interpolate_row_range(disparity, begin, end); });
}

void PostProcessor::interpolate_row_range(cv::Mat& disparity, int row_begin, int row_end) const {
  for (int v = row_begin; v < row_end; ++v) {
    auto* d = disparity.ptr<float>(v);
    int last_valid = -1;
    for (int u = 0; u < disparity.cols; ++u) {
      if (d[u] < 0.0F) {
        continue;
      }
      const int gap = u - last_valid - 1;
      if (last_valid >= 0 && gap > 0 && gap <= parameters_.ipol_gap_width) {
        const float a = d[last_valid];
        const float b = d[u];
        const float fill = std::abs(a - b) < kGapEndsSimilar ? 0.5F * (a + b) : std::min(a, b);
        std::fill(d + last_valid + 1, d + u, fill);
      }
      last_valid = u;
    }
  }
}

void PostProcessor::adaptive_mean(cv::Mat& disparity) {
  scratch_.create(disparity.size(), CV_32FC1);
  for_row_bands(disparity.rows, threads_, [&](int begin, int end) {
    adaptive_pass(disparity, scratch_, false, begin, end);
  });
  for_row_bands(disparity.rows, threads_, [&](int begin, int end) {
    adaptive_pass(scratch_, disparity, true, begin, end);
  });
}

void PostProcessor::median(cv::Mat& disparity) {
  // OpenCV's vectorised 3x3 median is exact wherever the whole window is valid (the 3x3
  // minimum is >= 0); only pixels next to invalid ones need the median of their valid part.
  cv::medianBlur(disparity, scratch_, 3);
  cv::erode(disparity, window_min_, cv::Mat());
  disparity.copyTo(left_copy_);
  const int last_row = disparity.rows - 1;
  const int last_col = disparity.cols - 1;
  for (int v = 0; v <= last_row; ++v) {
    auto* out = disparity.ptr<float>(v);
    const auto* blurred = scratch_.ptr<float>(v);
    const auto* minimum = window_min_.ptr<float>(v);
    for (int u = 0; u <= last_col; ++u) {
      const bool border = u == 0 || v == 0 || u == last_col || v == last_row;
      if (out[u] >= 0.0F) {
        out[u] = minimum[u] >= 0.0F && !border ? blurred[u] : valid_median(left_copy_, u, v);
      }
    }
  }
}

float PostProcessor::valid_median(const cv::Mat& disparity, int u, int v) {
  float window[9];
  int count = 0;
  for (int r = std::max(0, v - 1); r <= std::min(disparity.rows - 1, v + 1); ++r) {
    const auto* in = disparity.ptr<float>(r);
    for (int c = std::max(0, u - 1); c <= std::min(disparity.cols - 1, u + 1); ++c) {
      if (in[c] >= 0.0F) {
        window[count++] = in[c];
      }
    }
  }
  std::nth_element(window, window + count / 2, window + count);
  return window[count / 2];
}

}  // namespace endoscan::stereo
