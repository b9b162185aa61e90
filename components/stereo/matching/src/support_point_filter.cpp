#include "endoscan/stereo/support_point_filter.hpp"

#include "row_bands.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <limits>

namespace endoscan::stereo {

SupportPointFilter::SupportPointFilter(const ElasParameters& parameters)
    : parameters_(parameters) {}

void SupportPointFilter::remove_inconsistent(cv::Mat& grid, int threads) {
  // Decide on the unfiltered grid so that neither the order of removal nor the bands matter.
  grid.copyTo(original_);
  for_row_bands(grid.rows, threads, [&](int begin, int end) {
    for (int row = begin; row < end; ++row) {
      auto* cells = grid.ptr<std::int16_t>(row);
      for (int col = 0; col < grid.cols; ++col) {
        if (cells[col] >= 0 &&
            agreeing_neighbours(original_, row, col) < parameters_.incon_min_support) {
          cells[col] = -1;
        }
      }
    }
  });
}

int SupportPointFilter::agreeing_neighbours(const cv::Mat& grid, int row, int col) const {
  const int radius = parameters_.incon_window_size;
  const int d = grid.at<std::int16_t>(row, col);
  int agreeing = 0;
  for (int r = std::max(0, row - radius); r <= std::min(grid.rows - 1, row + radius); ++r) {
    const auto* cells = grid.ptr<std::int16_t>(r);
    for (int c = std::max(0, col - radius); c <= std::min(grid.cols - 1, col + radius); ++c) {
      if (cells[c] >= 0 && std::abs(cells[c] - d) <= parameters_.incon_threshold) {
        ++agreeing;
      }
    }
  }
  return agreeing - 1;  // itself
}

void SupportPointFilter::remove_redundant(cv::Mat& grid) const {
  for (int row = 0; row < grid.rows; ++row) {
    auto* cells = grid.ptr<std::int16_t>(row);
    for (int col = 0; col < grid.cols; ++col) {
      if (cells[col] < 0) {
        continue;
      }
      const bool along_row = redundant(grid, row, col, 0, -1) && redundant(grid, row, col, 0, 1);
      const bool along_col = redundant(grid, row, col, -1, 0) && redundant(grid, row, col, 1, 0);
      if (along_row || along_col) {
        cells[col] = -1;
      }
    }
  }
}

bool SupportPointFilter::redundant(const cv::Mat& grid, int row, int col, int step_row,
                                   int step_col) const {
  constexpr int kRedundantThreshold = 1;
  const int d = grid.at<std::int16_t>(row, col);
  for (int i = 1; i <= parameters_.incon_window_size; ++i) {
    const int r = row + i * step_row;
    const int c = col + i * step_col;
    if (r < 0 || r >= grid.rows || c < 0 || c >= grid.cols) {
      return false;
    }
    const int other = grid.at<std::int16_t>(r, c);
    if (other >= 0 && std::abs(other - d) <= kRedundantThreshold) {
      return true;
    }
  }
  return false;
}

void SupportPointFilter::to_points(const cv::Mat& grid, int step_px,
                                   std::vector<SupportPoint>& points) {
  points.clear();
  for (int row = 0; row < grid.rows; ++row) {
    const auto* cells = grid.ptr<std::int16_t>(row);
    for (int col = 0; col < grid.cols; ++col) {
      if (cells[col] >= 0) {
        points.push_back({col * step_px, row * step_px, cells[col]});
      }
    }
  }
}

void SupportPointFilter::to_right_image(const std::vector<SupportPoint>& left,
                                        std::vector<SupportPoint>& right) {
  right.clear();
  for (const SupportPoint& p : left) {
    right.push_back({p.u - p.d, p.v, p.d});
  }
}

void SupportPointFilter::add_corners(cv::Size image_size, std::vector<SupportPoint>& points) {
  if (points.empty()) {
    return;
  }
  const int corners[4][2] = {{0, 0},
                             {image_size.width - 1, 0},
                             {0, image_size.height - 1},
                             {image_size.width - 1, image_size.height - 1}};
  const std::size_t count = points.size();
  for (const auto& corner : corners) {
    long best_distance = std::numeric_limits<long>::max();
    int best_d = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const long du = points[i].u - corner[0];
      const long dv = points[i].v - corner[1];
      if (du * du + dv * dv < best_distance) {
        best_distance = du * du + dv * dv;
        best_d = points[i].d;
      }
    }
    points.push_back({corner[0], corner[1], best_d});
  }
}

}  // namespace endoscan::stereo
