#pragma once
/// @file disparity_grid.hpp
/// ELAS step 5: per-cell disparity candidate lists from the support points.

#include "endoscan/stereo/support_point_matcher.hpp"

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace endoscan::stereo {

/// The image is cut into grid_size px cells. Each support point marks d - 1, d, d + 1 in its
/// cell; the marks are dilated over the 3x3 neighbouring cells; each cell's marked
/// disparities, ascending, are its candidate list. Keeps its buffers between calls.
class DisparityGrid {
 public:
  void build(const std::vector<SupportPoint>& points, cv::Size image_size, int grid_size_px,
             int disp_min, int disp_max);

  int grid_size_px() const { return grid_size_px_; }
  /// Candidates of the cell holding pixel (u, v); `count` receives their number.
  const std::int16_t* candidates(int u, int v, int& count) const {
    const int cell = (v / grid_size_px_) * cols_ + u / grid_size_px_;
    count = offsets_[cell + 1] - offsets_[cell];
    return lists_.data() + offsets_[cell];
  }

 private:
  void mark(int cell, int d);
  std::size_t cell_offset(int row, int col) const {
    return (static_cast<std::size_t>(row) * static_cast<std::size_t>(cols_) +
            static_cast<std::size_t>(col)) * static_cast<std::size_t>(words_);
  }

  int grid_size_px_ = 1;
  int cols_ = 0;
  int rows_ = 0;
  int disp_min_ = 0;
  int disp_max_ = 0;
  int words_ = 0;  ///< 64-bit words per cell bitset
  std::vector<std::uint64_t> marks_;
  std::vector<std::uint64_t> dilated_;
  std::vector<int> offsets_;
  std::vector<std::int16_t> lists_;
};

}  // namespace endoscan::stereo
