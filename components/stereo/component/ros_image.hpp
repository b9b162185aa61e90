#pragma once
/// @file ros_image.hpp
/// sensor_msgs/Image <-> cv::Mat for the image encodings the cameras publish.

#include "endoscan/core/status.hpp"

#include <endoscan/msgs.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace endoscan::stereo {

/// bgr8, rgb8 (converted to bgr), mono8 and 32FC1 into a cv::Mat that owns its pixels.
/// Fails, naming the problem, on another encoding, big-endian data, a step smaller than a
/// row or a data size that does not match height x step.
core::Status from_image_msg(const sensor_msgs::msg::Image& msg, cv::Mat* image);

/// CV_8UC3 (bgr8), CV_8UC1 (mono8) or CV_32FC1 (32FC1); any other type is an error.
core::Status to_image_msg(const cv::Mat& image, std::int64_t stamp_ns, const std::string& frame_id,
                          sensor_msgs::msg::Image* msg);

}  // namespace endoscan::stereo
