#include "endoscan/stereo/frame_checks.hpp"

#include <opencv2/imgproc.hpp>

#include <string>

namespace endoscan::stereo {
namespace {

using core::Status;

std::string size_text(const cv::Size& size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

Status check_size(const cv::Mat& image, const cv::Size& expected, const char* which) {
  if (expected.empty() || image.size() == expected) return Status::ok();
  return Status::error(std::string(which) + " image is " + size_text(image.size()) +
                       " px but the calibration is for " + size_text(expected) +
                       " px (set the camera to the calibrated resolution or recalibrate)");
}

}  // namespace

Status ensure_bgr8(cv::Mat* image) {
  switch (image->type()) {
    case CV_8UC3: return Status::ok();
    case CV_8UC1: cv::cvtColor(*image, *image, cv::COLOR_GRAY2BGR); return Status::ok();
    case CV_8UC4: cv::cvtColor(*image, *image, cv::COLOR_BGRA2BGR); return Status::ok();
    default:
      return Status::error("frame has OpenCV type " + std::to_string(image->type()) +
                           ", expected 8-bit colour or grey");
  }
}

Status check_pair(const StereoPair& pair, const cv::Size& left_size_px,
                  const cv::Size& right_size_px) {
  if (pair.left.type() != CV_8UC3 || pair.right.type() != CV_8UC3) {
    return Status::error("stereo pair is not bgr8");
  }
  if (Status left = check_size(pair.left, left_size_px, "left"); !left) return left;
  return check_size(pair.right, right_size_px, "right");
}

}  // namespace endoscan::stereo
