#pragma once
/// @file support_point_filter.hpp
/// ELAS step 3: drop inconsistent and redundant support points; corners.

#include "endoscan/stereo/elas_parameters.hpp"
#include "endoscan/stereo/support_point_matcher.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace endoscan::stereo {

/// Works on the support point grid of SupportPointMatcher (CV_16S, -1 = none).
/// Inconsistent: fewer than incon_min_support neighbours within incon_window_size cells agree
/// within incon_threshold px. Redundant: a point with agreeing (|dd| <= 1) neighbours on both
/// sides along its row or its column, within incon_window_size cells; removed in scan order so
/// that long runs keep a point every few cells.
class SupportPointFilter {
 public:
  explicit SupportPointFilter(const ElasParameters& parameters);

  /// Rows are split into `threads` bands.
  void remove_inconsistent(cv::Mat& grid, int threads = 1);
  void remove_redundant(cv::Mat& grid) const;
  /// The points of a grid, in left image pixels.
  static void to_points(const cv::Mat& grid, int step_px, std::vector<SupportPoint>& points);
  /// The same points at (u - d, v): where they appear in the right image.
  static void to_right_image(const std::vector<SupportPoint>& left,
                             std::vector<SupportPoint>& right);
  /// Appends the four image corners with the disparity of the nearest point.
  static void add_corners(cv::Size image_size, std::vector<SupportPoint>& points);

 private:
  int agreeing_neighbours(const cv::Mat& grid, int row, int col) const;
  bool redundant(const cv::Mat& grid, int row, int col, int step_row, int step_col) const;

  ElasParameters parameters_;
  cv::Mat original_;  ///< the grid before removal
};

}  // namespace endoscan::stereo
