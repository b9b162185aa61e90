#pragma once
/// @file post_processor.hpp
/// ELAS steps 7-8: left-right check, speckle removal, gap interpolation, filters.

#include "endoscan/stereo/elas_parameters.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace endoscan::stereo {

/// Works on CV_32F disparity maps with -1 for invalid pixels. Keeps its buffers between calls.
class PostProcessor {
 public:
  static constexpr float kInvalid = -1.0F;

  /// `threads` split rows into bands for the check, the gap interpolation and the mean filter
  /// (speckle removal and the median are serial).
  explicit PostProcessor(const ElasParameters& parameters, int threads = 1);

  /// Invalidates left pixels whose right match (u - d) disagrees by more than lr_threshold, and
  /// right pixels whose left match (u + d) does. Both maps are checked against the originals.
  void left_right_check(cv::Mat& left, cv::Mat& right);
  /// Speckles, then gaps, then the filters the parameters enable.
  void process(cv::Mat& disparity);

  void remove_speckles(cv::Mat& disparity);
  void interpolate_gaps(cv::Mat& disparity);
  void adaptive_mean(cv::Mat& disparity);
  /// 3x3 median over the valid pixels of each window (borders: the part inside the image).
  void median(cv::Mat& disparity);

 private:
  void check_rows(cv::Mat& left, cv::Mat& right, int row_begin, int row_end) const;
  void interpolate_rows(cv::Mat& disparity) const;
  void interpolate_row_range(cv::Mat& disparity, int row_begin, int row_end) const;
  static float valid_median(const cv::Mat& disparity, int u, int v);

  ElasParameters parameters_;
  int threads_ = 1;
  cv::Mat left_copy_, right_copy_, fixed_, scratch_, columns_, window_min_;
  cv::Mat speckle_buffer_;
};

}  // namespace endoscan::stereo
