#pragma once
/// @file stereo_reconstructor.hpp
/// The stereo pipeline in one class: rectify, match, build the surface.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"
#include "endoscan/stereo/disparity_matcher.hpp"
#include "endoscan/stereo/stereo_rectifier.hpp"
#include "endoscan/stereo/surface_builder.hpp"
#include "endoscan/stereo/surface_cloud.hpp"

#include <opencv2/core.hpp>

#include <memory>

namespace endoscan::stereo {

/// What StereoReconstructor runs: the matcher (ELAS robotics by default) and the surface
/// options (see their structs for the defaults).
struct ReconstructionOptions {
  MatcherOptions matcher;
  SurfaceOptions surface;
};

/// One reconstruction and what each step cost (wall-clock milliseconds).
struct Reconstruction {
  cv::Mat left_rect;     ///< rectified left image (the input's type)
  cv::Mat right_rect;
  cv::Mat disparity_px;  ///< CV_32F, left rectified image, 0 where invalid
  SurfaceCloud cloud;    ///< left camera frame (the raw one, not the rectified), metres
  double rectify_ms = 0.0;
  double match_ms = 0.0;
  double surface_ms = 0.0;
};

/// The algorithm behind the stereo_reconstruction component, `endoscan stereo` and the
/// evaluation, as in stereo_image_proc: a reusable class, the component a thin shell. It
/// owns the rectification maps (from a calibration or a camera_info pair), one matcher and
/// the surface builder. Not thread-safe (the matcher keeps work buffers); one per thread.
class StereoReconstructor {
 public:
  /// Validates the options (message names the field) and builds the rectifier and matcher.
  core::Status init(const StereoCalibration& calibration, const ReconstructionOptions& options);
  bool ready() const { return matcher_ != nullptr; }

  /// Raw (distorted) pair -> rectified pair, disparity and cloud. `with_cloud` false skips
  /// the surface (normals cost about as much as the matching).
  core::Status reconstruct(const cv::Mat& left_raw, const cv::Mat& right_raw, bool with_cloud,
                           Reconstruction* out);

  const StereoRectifier& rectifier() const { return rectifier_; }

 private:
  /// Rectified left frame -> left camera frame (the transpose of the left R).
  cv::Matx33d camera_from_rectified_ = cv::Matx33d::eye();
  StereoRectifier rectifier_;
  std::unique_ptr<DisparityMatcher> matcher_;
  SurfaceBuilder surface_builder_;
};

}  // namespace endoscan::stereo
