#pragma once
/// @file video_fixtures.hpp
/// Test support: small video files whose frames carry their number, robust to MJPEG.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace endoscan::stereo::test {

/// 64x48 px frames; the id's 8 bits are 8x8 px blocks (white = 1) on rows 16..23, aligned
/// with JPEG's 8x8 blocks so compression cannot flip a bit.
constexpr int kWidthPx = 64;
constexpr int kHeightPx = 48;

cv::Mat id_frame(int id, const cv::Size& size = {kWidthPx, kHeightPx});
/// The id id_frame() drew, read back from a decoded frame; -1 if a block is ambiguous.
int decode_id(const cv::Mat& frame);

/// A fresh directory under the system temp dir, removed by the caller (or the OS).
std::string make_temp_dir(const std::string& tag);
/// Writes `frames` as MJPEG .avi at 25 fps; false if the writer fails.
bool write_video(const std::string& path, const std::vector<cv::Mat>& frames);
/// Frames with ids first, first + 1, ... first + count - 1.
std::vector<cv::Mat> id_frames(int first, int count, const cv::Size& size = {kWidthPx, kHeightPx});

}  // namespace endoscan::stereo::test
