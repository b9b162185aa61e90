#pragma once
/// @file frame_packing.hpp
/// Splitting one packed frame into its two views, and packing two views (tests, recording).

#include "endoscan/core/status.hpp"

#include <opencv2/core.hpp>

namespace endoscan::stereo {

/// How two views share one frame.
enum class FramePacking {
  kSideBySide,      ///< columns [0, w/2) left, [w/2, w) right
  kLineInterlaced,  ///< even rows left, odd rows right (each view half the height)
};

/// Splits `packed` into deep copies of its views. Error (naming the size) when the frame is
/// empty or its width (side by side) or height (interlaced) is odd.
core::Status split_frame(const cv::Mat& packed, FramePacking packing, cv::Mat* left,
                         cv::Mat* right);

/// The inverse of split_frame; views must have equal size and type.
core::Status pack_frame(const cv::Mat& left, const cv::Mat& right, FramePacking packing,
                        cv::Mat* packed);

}  // namespace endoscan::stereo
