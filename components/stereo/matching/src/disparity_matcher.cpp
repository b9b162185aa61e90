#include "endoscan/stereo/disparity_matcher.hpp"

#include "endoscan/stereo/elas.hpp"
#include "endoscan/stereo/sgbm_matcher.hpp"

#include <opencv2/imgproc.hpp>

#include <string>

namespace endoscan::stereo {
namespace {

constexpr int kMaxThreads = 64;

std::string size_text(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

core::Status to_gray(const cv::Mat& image, const char* which, cv::Mat& gray) {
  if (image.type() == CV_8UC1) {
    gray = image;
  } else if (image.type() == CV_8UC3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    return core::Status::error(std::string(which) +
                               " image must be CV_8UC1 (mono8) or CV_8UC3 (bgr8), got type " +
                               std::to_string(image.type()));
  }
  return core::Status::ok();
}

core::Status validate_sgbm(const MatcherOptions& o) {
  if (o.sgbm_block_size < 1 || o.sgbm_block_size > 11 || o.sgbm_block_size % 2 == 0) {
    return core::Status::error("MatcherOptions.sgbm_block_size must be odd, 1..11");
  }
  if (o.sgbm_p1 < 0 || o.sgbm_p2 < 0) {
    return core::Status::error("MatcherOptions.sgbm_p1/sgbm_p2 must be >= 0 (0 = default)");
  }
  if (o.sgbm_p1 > 0 && o.sgbm_p2 > 0 && o.sgbm_p2 <= o.sgbm_p1) {
    return core::Status::error("MatcherOptions.sgbm_p2 must exceed sgbm_p1");
  }
  if (o.sgbm_uniqueness_percent < 0 || o.sgbm_speckle_window_px < 0 ||
      o.sgbm_speckle_range_px < 0 || o.sgbm_prefilter_cap < 1) {
    return core::Status::error(
        "MatcherOptions.sgbm_uniqueness_percent, sgbm_speckle_window_px and "
        "sgbm_speckle_range_px must be >= 0, sgbm_prefilter_cap >= 1");
  }
  return core::Status::ok();
}

core::Status validate(const MatcherOptions& o) {
  if (o.disp_min < 0) {
    return core::Status::error("MatcherOptions.disp_min must be >= 0, got " +
                               std::to_string(o.disp_min));
  }
  if (o.disp_max < o.disp_min) {
    return core::Status::error("MatcherOptions.disp_max (" + std::to_string(o.disp_max) +
                               ") must be >= disp_min (" + std::to_string(o.disp_min) + ")");
  }
  if (o.threads < 1 || o.threads > kMaxThreads) {
    return core::Status::error("MatcherOptions.threads must be 1.." +
                               std::to_string(kMaxThreads) + ", got " +
                               std::to_string(o.threads));
  }
  if (o.method == MatcherMethod::kSgbm) {
    return validate_sgbm(o);
  }
  if (o.preset != "robotics" && o.preset != "middlebury") {
    return core::Status::error("MatcherOptions.preset must be \"robotics\" or \"middlebury\", got \"" +
                               o.preset + "\"");
  }
  return core::Status::ok();
}

}  // namespace

core::Status prepare_stereo_pair(const cv::Mat& left, const cv::Mat& right, int disp_min,
                                 int disp_max, cv::Mat& left_gray, cv::Mat& right_gray) {
  if (left.empty() || right.empty()) {
    return core::Status::error(std::string(left.empty() ? "left" : "right") + " image is empty");
  }
  if (left.size() != right.size()) {
    return core::Status::error("image size mismatch: left " + size_text(left) + ", right " +
                               size_text(right));
  }
  if (left.type() != right.type()) {
    return core::Status::error("left and right images differ in type (" +
                               std::to_string(left.type()) + " vs " +
                               std::to_string(right.type()) + ")");
  }
  if (disp_min < 0 || disp_max < disp_min) {
    return core::Status::error("disparity range " + std::to_string(disp_min) + ".." +
                               std::to_string(disp_max) + " is empty or negative");
  }
  if (disp_max >= left.cols) {
    return core::Status::error("disp_max (" + std::to_string(disp_max) +
                               ") must be smaller than the image width (" +
                               std::to_string(left.cols) + ")");
  }
  if (core::Status s = to_gray(left, "left", left_gray); !s) {
    return s;
  }
  return to_gray(right, "right", right_gray);
}

const char* matcher_method_name(MatcherMethod method) {
  return method == MatcherMethod::kSgbm ? "sgbm" : "elas";
}

core::Status parse_matcher_method(const std::string& name, MatcherMethod* method) {
  if (name != "elas" && name != "sgbm") return core::Status::error("unknown stereo method '" + name + "' (elas or sgbm)");
  *method = name == "sgbm" ? MatcherMethod::kSgbm : MatcherMethod::kElas;
  return core::Status::ok();
}

core::Status make_matcher(const MatcherOptions& options, std::unique_ptr<DisparityMatcher>* out) {
  if (out == nullptr) {
    return core::Status::error("make_matcher: out is null");
  }
  if (core::Status valid = validate(options); !valid) {
    return valid;
  }
  if (options.method == MatcherMethod::kSgbm) {
    *out = std::make_unique<SgbmMatcher>(options);
    return core::Status::ok();
  }
  ElasParameters parameters =
      options.preset == "middlebury" ? ElasParameters::middlebury() : ElasParameters::robotics();
  parameters.disp_min = options.disp_min;
  parameters.disp_max = options.disp_max;
  if (core::Status valid = parameters.validate(); !valid) {
    return valid;
  }
  *out = std::make_unique<Elas>(parameters, options.threads);
  return core::Status::ok();
}

}  // namespace endoscan::stereo
