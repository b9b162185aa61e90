#include "endoscan/stereo/disparity_grid.hpp"

#include <algorithm>

namespace endoscan::stereo {

void DisparityGrid::build(const std::vector<SupportPoint>& points, cv::Size image_size,
                          int grid_size_px, int disp_min, int disp_max) {
  grid_size_px_ = grid_size_px;
  cols_ = (image_size.width + grid_size_px - 1) / grid_size_px;
  rows_ = (image_size.height + grid_size_px - 1) / grid_size_px;
  disp_min_ = disp_min;
  disp_max_ = disp_max;
  words_ = (disp_max - disp_min) / 64 + 1;
  const auto cells = static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_);
  marks_.assign(cells * static_cast<std::size_t>(words_), 0);
  dilated_.assign(cells * static_cast<std::size_t>(words_), 0);
  for (const SupportPoint& p : points) {
    if (p.u < 0 || p.u >= image_size.width || p.v < 0 || p.v >= image_size.height) {
      continue;
    }
    const int cell = (p.v / grid_size_px) * cols_ + p.u / grid_size_px;
    for (int d = p.d - 1; d <= p.d + 1; ++d) {
      mark(cell, d);
    }
  }
  for (int row = 0; row < rows_; ++row) {
    for (int col = 0; col < cols_; ++col) {
      std::uint64_t* out = &dilated_[cell_offset(row, col)];
      for (int r = std::max(0, row - 1); r <= std::min(rows_ - 1, row + 1); ++r) {
        for (int c = std::max(0, col - 1); c <= std::min(cols_ - 1, col + 1); ++c) {
          const std::uint64_t* in = &marks_[cell_offset(r, c)];
          for (int w = 0; w < words_; ++w) {
            out[w] |= in[w];
          }
        }
      }
    }
  }
  offsets_.assign(cells + 1, 0);
  lists_.clear();
  for (std::size_t cell = 0; cell < cells; ++cell) {
    const std::uint64_t* bits = &dilated_[cell * static_cast<std::size_t>(words_)];
    for (int w = 0; w < words_; ++w) {
      for (std::uint64_t word = bits[w]; word != 0; word &= word - 1) {
        lists_.push_back(static_cast<std::int16_t>(disp_min_ + 64 * w + __builtin_ctzll(word)));
      }
    }
    offsets_[cell + 1] = static_cast<int>(lists_.size());
  }
}

void DisparityGrid::mark(int cell, int d) {
  if (d < disp_min_ || d > disp_max_) {
    return;
  }
  const int bit = d - disp_min_;
  marks_[static_cast<std::size_t>(cell) * static_cast<std::size_t>(words_) + static_cast<std::size_t>(bit / 64)] |= std::uint64_t{1} << (bit % 64);
}

}  // namespace endoscan::stereo
