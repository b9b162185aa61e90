#pragma once
/// @file sgbm_matcher.hpp
/// OpenCV's semi-global block matcher behind the DisparityMatcher interface.

#include "endoscan/stereo/disparity_matcher.hpp"

#include <opencv2/calib3d.hpp>

#include <string>

namespace endoscan::stereo {

/// Wraps cv::StereoSGBM (Hirschmueller 2008). The disparity range disp_min..disp_max becomes
/// minDisparity = disp_min and numDisparities rounded up to a multiple of 16; the 4-bit
/// fixed-point output becomes float pixels, with invalid and out-of-range pixels 0. OpenCV's
/// thread count is set to `threads` for the call and restored afterwards (it is global).
class SgbmMatcher : public DisparityMatcher {
 public:
  /// Expects options already checked by make_matcher().
  explicit SgbmMatcher(const MatcherOptions& options);

  core::Status compute(const cv::Mat& left, const cv::Mat& right,
                       cv::Mat& disparity_left) override;
  std::string name() const override { return "sgbm"; }

 private:
  MatcherOptions options_;
  cv::Ptr<cv::StereoSGBM> sgbm_;
  cv::Mat left_gray_, right_gray_, fixed_point_;
};

}  // namespace endoscan::stereo
