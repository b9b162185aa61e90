#include "endoscan/scan/frame_quality.hpp"

#include "depth_checks.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace endoscan::scan {
namespace {

using core::Status;
constexpr const char* kOwner = "frame_quality";
constexpr int kMinSidePx = 16;
// Below this mean (DN) the frame is dark: contrast is noise over nothing, report 0.
constexpr double kMinMeanForContrastDn = 0.5;

Status check_frame(const cv::Mat& mono8) {
  if (mono8.empty()) return Status::error("frame_quality: the frame is empty");
  if (mono8.type() != CV_8UC1) {
    return Status::error("frame_quality: the frame must be mono8 (CV_8UC1), got type " +
                         std::to_string(mono8.type()));
  }
  if (mono8.cols < kMinSidePx || mono8.rows < kMinSidePx) {
    return Status::error("frame_quality: the frame is " + std::to_string(mono8.cols) + "x" +
                         std::to_string(mono8.rows) + ", smaller than 16x16");
  }
  return Status::ok();
}

cv::Mat disc_mask(cv::Size size, double fraction) {
  cv::Mat mask(size, CV_8UC1, cv::Scalar(0));
  const double radius = 0.5 * fraction * std::min(size.width, size.height);
  cv::circle(mask, cv::Point(size.width / 2, size.height / 2), static_cast<int>(radius),
             cv::Scalar(255), cv::FILLED);
  return mask;
}

// The band between the honeycomb's scale and the local level's: mean |fine - local| (DN).
double texture_deviation_dn(const cv::Mat& mono8, const cv::Mat& mask, const FrameQualityOptions& options) {
  cv::Mat fine;
  mono8.convertTo(fine, CV_32F);
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), options.smoothing_px);
  cv::Mat local;
  cv::GaussianBlur(fine, local, cv::Size(0, 0), options.texture_scale_px);
  cv::Mat deviation;
  cv::absdiff(fine, local, deviation);
  return cv::mean(deviation, mask)[0];
}

}  // namespace

Status validate(const FrameQualityOptions& options) {
  using depth_detail::check_range;
  if (Status s = check_range(kOwner, "dark_offset_dn", options.dark_offset_dn, 0.0, 100.0, "DN");
      !s) {
    return s;
  }
  if (Status s = check_range(kOwner, "disc_fraction", options.disc_fraction, 0.2, 1.0, ""); !s) {
    return s;
  }
  if (Status s = check_range(kOwner, "smoothing_px", options.smoothing_px, 0.5, 20.0, "px"); !s) {
    return s;
  }
  if (Status s = check_range(kOwner, "texture_scale_px", options.texture_scale_px, 2.0, 50.0, "px"); !s) {
    return s;
  }
  if (options.texture_scale_px <= options.smoothing_px) {
    return Status::error("frame_quality: texture_scale_px (" + std::to_string(options.texture_scale_px) +
                         ") must exceed smoothing_px (" + std::to_string(options.smoothing_px) + ")");
  }
  return Status::ok();
}

Status measure_frame_quality(const cv::Mat& mono8, const FrameQualityOptions& options,
                             FrameQuality* quality) {
  if (quality == nullptr) return Status::error("frame_quality: no output given");
  if (Status s = validate(options); !s) return s;
  if (Status s = check_frame(mono8); !s) return s;
  const cv::Mat mask = disc_mask(mono8.size(), options.disc_fraction);
  cv::Scalar mean, stddev;
  cv::meanStdDev(mono8, mean, stddev, mask);
  FrameQuality result;
  result.mean_dn = std::max(0.0, mean[0] - options.dark_offset_dn);
  result.stddev_dn = stddev[0];
  if (result.mean_dn > kMinMeanForContrastDn) result.contrast = texture_deviation_dn(mono8, mask, options) / result.mean_dn;
  *quality = result;
  return Status::ok();
}

}  // namespace endoscan::scan
