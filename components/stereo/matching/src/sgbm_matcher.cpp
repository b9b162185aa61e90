#include "endoscan/stereo/sgbm_matcher.hpp"

namespace endoscan::stereo {
namespace {

/// Restores OpenCV's global thread count when the call returns.
class ScopedCvThreads {
 public:
  explicit ScopedCvThreads(int threads) : previous_(cv::getNumThreads()) {
    cv::setNumThreads(threads);
  }
  ~ScopedCvThreads() { cv::setNumThreads(previous_); }
  ScopedCvThreads(const ScopedCvThreads&) = delete;
  ScopedCvThreads& operator=(const ScopedCvThreads&) = delete;

 private:
  int previous_;
};

int opencv_mode(SgbmMode mode) {
  switch (mode) {
    case SgbmMode::kHh:
      return cv::StereoSGBM::MODE_HH;
    case SgbmMode::kSgbm3Way:
      return cv::StereoSGBM::MODE_SGBM_3WAY;
    case SgbmMode::kHh4:
      return cv::StereoSGBM::MODE_HH4;
    case SgbmMode::kSgbm:
      break;
  }
  return cv::StereoSGBM::MODE_SGBM;
}

}  // namespace

SgbmMatcher::SgbmMatcher(const MatcherOptions& options) : options_(options) {
  const int block = options.sgbm_block_size;
  const int range = options.disp_max - options.disp_min + 1;
  const int num_disparities = (range + 15) / 16 * 16;
  const int p1 = options.sgbm_p1 > 0 ? options.sgbm_p1 : 8 * block * block;
  const int p2 = options.sgbm_p2 > 0 ? options.sgbm_p2 : 32 * block * block;
  sgbm_ = cv::StereoSGBM::create(options.disp_min, num_disparities, block, p1, p2,
                                 options.sgbm_lr_max_diff_px, options.sgbm_prefilter_cap,
                                 options.sgbm_uniqueness_percent, options.sgbm_speckle_window_px,
                                 options.sgbm_speckle_range_px, opencv_mode(options.sgbm_mode));
}

core::Status SgbmMatcher::compute(const cv::Mat& left, const cv::Mat& right,
                                  cv::Mat& disparity_left) {
  if (core::Status valid = prepare_stereo_pair(left, right, options_.disp_min, options_.disp_max,
                                               left_gray_, right_gray_);
      !valid) {
    return valid;
  }
  {
    const ScopedCvThreads threads(options_.threads);
    sgbm_->compute(left_gray_, right_gray_, fixed_point_);
  }
  // 4 fractional bits; below disp_min marks invalid, above disp_max is the rounded-up range.
  disparity_left.create(fixed_point_.size(), CV_32FC1);
  const int lo = options_.disp_min * 16;
  const int hi = options_.disp_max * 16;
  for (int v = 0; v < fixed_point_.rows; ++v) {
    const auto* in = fixed_point_.ptr<std::int16_t>(v);
    auto* out = disparity_left.ptr<float>(v);
    for (int u = 0; u < fixed_point_.cols; ++u) {
      out[u] = in[u] >= lo && in[u] <= hi ? static_cast<float>(in[u]) / 16.0F : 0.0F;
    }
  }
  return core::Status::ok();
}

}  // namespace endoscan::stereo
