#pragma once
/// @file frame_checks.hpp
/// Checks a grabbed pair against what the calibration expects.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/stereo_source.hpp"

#include <opencv2/core.hpp>

namespace endoscan::stereo {

/// Error naming both sizes when `pair`'s views are not `left_size_px` / `right_size_px`
/// (a calibration made at another resolution, or a device that ignored the requested size),
/// or when a view is not 8-bit 3-channel. An empty expected size accepts any size.
/// Converts a grabbed view to bgr8 in place: mono8 and bgra8 are converted, other types
/// (16-bit, float) are an error naming the type, since a camera driver never should give them.
core::Status ensure_bgr8(cv::Mat* image);

core::Status check_pair(const StereoPair& pair, const cv::Size& left_size_px,
                        const cv::Size& right_size_px);

}  // namespace endoscan::stereo
