#pragma once
/// @file stereo_refiner.hpp
/// Optional step 4b of the marker tracker: the left pose refined with the right image.

#include "endoscan/marker/dot_detector.hpp"
#include "endoscan/marker/marker.hpp"
#include "endoscan/marker/pose_estimator.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace endoscan::marker {

/// Defaults: a right dot accepted within 3 px of the left pose's projection, at least 4 of
/// them, up to 10 Levenberg-Marquardt iterations, the joint RMS at most 1 px, no dot beyond
/// 2.5 px (else the mono pose stands), the same 0.1 px residual floor as the mono fit.
struct StereoRefinerOptions {
  double max_shift_px = 3.0;
  int min_right_dots = 4;
  int max_iterations = 10;
  double max_rms_px = 1.0;
  double max_dot_residual_px = 2.5;
  double residual_floor_px = 0.1;
};

/// Finds the marker's dots in the right raw image where the left pose projects them (the
/// dot detector in small windows, no identification needed) and refines the left pose by
/// minimising the reprojection error in both images at once: Levenberg-Marquardt on
/// (rvec, tvec) of the left camera, the right residuals' Jacobian chained through the stereo
/// extrinsics (cv::composeRT). The covariance is recomputed from the joint Jacobian. Keeps
/// the mono pose (and says why) when the right image does not confirm it. Keeps detector
/// buffers: not thread-safe.
class StereoRefiner {
 public:
  StereoRefiner(const Marker& marker, const stereo::StereoCalibration& calibration,
                const StereoRefinerOptions& options, const DotDetectorOptions& detector);

  /// `right_grey`: the right raw image, mono8. On success updates `pose` (rvec, tvec,
  /// T_camera_marker, covariance, rms_px over both images) and returns the right dots used.
  int refine(const cv::Mat& right_grey, PoseEstimate* pose, std::string* message);

 private:
  struct Observations {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
  };
  struct Step {
    cv::Mat residual;  ///< 2N x 1
    cv::Mat jacobian;  ///< 2N x 6, d residual / d(rvec, tvec)
  };
  Observations find_right_dots(const cv::Mat& right_grey, const PoseEstimate& pose);
  void right_pose(const cv::Vec3d& rvec, const cv::Vec3d& tvec, cv::Vec3d* rvec_right,
                  cv::Vec3d* tvec_right, cv::Mat* d_rvec_right) const;
  Step linearise(const Observations& left, const Observations& right, const cv::Vec3d& rvec,
                 const cv::Vec3d& tvec) const;
  bool optimise(const Observations& left, const Observations& right, cv::Vec3d* rvec,
                cv::Vec3d* tvec) const;
  bool fit_dropping_outlier(const Observations& left, Observations* right, cv::Vec3d* rvec,
                            cv::Vec3d* tvec, std::string* message) const;

  StereoRefinerOptions options_;
  std::vector<cv::Point3d> model_;
  std::vector<double> diameter_m_;
  cv::Matx33d K_left_, K_right_;
  cv::Mat D_left_, D_right_;
  cv::Vec3d rvec_right_left_;
  cv::Matx33d R_right_left_;
  cv::Vec3d T_right_left_m_;
  DotDetector detector_;
};

}  // namespace endoscan::marker
