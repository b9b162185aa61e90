#include "endoscan/stereo/frame_packing.hpp"

#include <string>

namespace endoscan::stereo {
namespace {

using core::Status;

std::string size_text(const cv::Mat& image) {
  return std::to_string(image.cols) + "x" + std::to_string(image.rows);
}

// Rows `first`, first + 2, ... of `packed`, copied into one view.
cv::Mat every_other_row(const cv::Mat& packed, int first) {
  cv::Mat view(packed.rows / 2, packed.cols, packed.type());
  for (int row = 0; row < view.rows; ++row) packed.row(2 * row + first).copyTo(view.row(row));
  return view;
}

}  // namespace

Status split_frame(const cv::Mat& packed, FramePacking packing, cv::Mat* left, cv::Mat* right) {
  if (packed.empty()) return Status::error("empty packed frame");
  if (packing == FramePacking::kSideBySide) {
    if (packed.cols % 2 != 0) {
      return Status::error("side-by-side frame " + size_text(packed) +
                           " has an odd width, so it cannot hold two equal views");
    }
    const int half = packed.cols / 2;
    *left = packed.colRange(0, half).clone();
    *right = packed.colRange(half, packed.cols).clone();
    return Status::ok();
  }
  if (packed.rows % 2 != 0) {
    return Status::error("line-interlaced frame " + size_text(packed) +
                         " has an odd height, so it cannot hold two equal views");
  }
  *left = every_other_row(packed, 0);
  *right = every_other_row(packed, 1);
  return Status::ok();
}

Status pack_frame(const cv::Mat& left, const cv::Mat& right, FramePacking packing,
                  cv::Mat* packed) {
  if (left.empty() || left.size() != right.size() || left.type() != right.type()) {
    return Status::error("views " + size_text(left) + " and " + size_text(right) +
                         " must be non-empty and of equal size and type");
  }
  if (packing == FramePacking::kSideBySide) {
    cv::hconcat(left, right, *packed);
    return Status::ok();
  }
  packed->create(left.rows * 2, left.cols, left.type());
  for (int row = 0; row < left.rows; ++row) {
    left.row(row).copyTo(packed->row(2 * row));
    right.row(row).copyTo(packed->row(2 * row + 1));
  }
  return Status::ok();
}

}  // namespace endoscan::stereo
