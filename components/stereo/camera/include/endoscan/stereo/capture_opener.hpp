#pragma once
/// @file capture_opener.hpp
/// Opens one cv::VideoCapture from a device path, index, URL or file, with clear errors.

#include "endoscan/core/status.hpp"

#include <opencv2/videoio.hpp>

#include <string>

namespace endoscan::stereo {

/// What is asked of a live device once it is open; files ignore it.
struct CaptureRequest {
  int width_px = 0;       ///< 0 = device default
  int height_px = 0;      ///< 0 = device default
  double rate_hz = 0.0;   ///< 0 = device default
};

/// True for "/dev/..." paths and plain indices ("0"), which are opened with V4L2.
bool is_v4l2_address(const std::string& address);
/// True for URLs ("rtsp://...") and GStreamer pipelines, opened with any backend.
bool is_stream_address(const std::string& address);

/// Opens `address` into `capture`: V4L2 for /dev paths and indices, FFmpeg (then any
/// backend) for files, any backend for URLs. Checks first that a device or file exists and
/// is readable, so the error says "not found" or "permission denied" rather than a backend's
/// guess. Never throws.
core::Status open_capture(const std::string& address, const CaptureRequest& request,
                          cv::VideoCapture* capture);

}  // namespace endoscan::stereo
