#pragma once
/// @file disparity_matcher.hpp
/// The stereo matcher interface (ELAS or OpenCV SGBM behind one call) and its factory.

#include "endoscan/core/status.hpp"

#include <opencv2/core.hpp>

#include <memory>
#include <string>

namespace endoscan::stereo {

/// A dense stereo matcher for a rectified pair. Disparities are CV_32F, in pixels, for the
/// LEFT image (left pixel (u, v) matches right pixel (u - d, v)), 0 where invalid.
/// Implementations keep their work buffers between calls, so one instance per thread.
class DisparityMatcher {
 public:
  virtual ~DisparityMatcher() = default;
  /// left/right: rectified CV_8UC1 (or CV_8UC3 bgr, converted to grey), same size. Returns
  /// an error naming the problem (empty, size mismatch, type, disparity range against the
  /// image width) and leaves `disparity_left` untouched; never throws on bad input.
  virtual core::Status compute(const cv::Mat& left, const cv::Mat& right,
                               cv::Mat& disparity_left) = 0;
  virtual std::string name() const = 0;
};

enum class MatcherMethod { kElas, kSgbm };

/// "elas" or "sgbm", as parameters and the command line spell them.
const char* matcher_method_name(MatcherMethod method);
/// The method named "elas" or "sgbm"; an error naming the text otherwise.
core::Status parse_matcher_method(const std::string& name, MatcherMethod* method);

/// OpenCV's SGBM dynamic-programming variants (cv::StereoSGBM::MODE_*).
enum class SgbmMode { kSgbm, kHh, kSgbm3Way, kHh4 };

/// What make_matcher() builds. Defaults: ELAS with the robotics preset over disparities
/// 0..255 on one thread; for SGBM a 5 px block with OpenCV's customary smoothness penalties
/// (P1 = 8 b^2, P2 = 32 b^2 on grey images), uniqueness 10%, speckles under 100 px with a
/// 2 px range removed, a 1 px left-right check.
struct MatcherOptions {
  MatcherMethod method = MatcherMethod::kElas;
  std::string preset = "robotics";  ///< ELAS parameter set: "robotics" or "middlebury"
  int disp_min = 0;                 ///< smallest disparity searched, px (>= 0)
  int disp_max = 255;               ///< largest disparity searched, px (< image width)
  int threads = 1;                  ///< worker threads, 1..64
  int sgbm_block_size = 5;          ///< odd, 1..11
  int sgbm_p1 = 0;                  ///< 0 = 8 * b^2
  int sgbm_p2 = 0;                  ///< 0 = 32 * b^2; must exceed P1
  int sgbm_uniqueness_percent = 10;
  int sgbm_speckle_window_px = 100;  ///< 0 disables speckle filtering
  int sgbm_speckle_range_px = 2;
  int sgbm_lr_max_diff_px = 1;      ///< left-right check; < 0 disables it
  int sgbm_prefilter_cap = 63;
  SgbmMode sgbm_mode = SgbmMode::kSgbm;
};

/// Checks `options` (the message names the field) and builds the matcher.
core::Status make_matcher(const MatcherOptions& options, std::unique_ptr<DisparityMatcher>* out);

/// The checks every matcher applies to its input: both images non-empty, same size, CV_8UC1
/// or CV_8UC3, 0 <= disp_min <= disp_max < width. On success `left_gray`/`right_gray` view
/// (grey input) or hold (bgr input, converted) the grey images.
core::Status prepare_stereo_pair(const cv::Mat& left, const cv::Mat& right, int disp_min,
                                 int disp_max, cv::Mat& left_gray, cv::Mat& right_gray);

}  // namespace endoscan::stereo
