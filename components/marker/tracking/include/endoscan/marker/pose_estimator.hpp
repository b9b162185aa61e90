#pragma once
/// @file pose_estimator.hpp
/// Step 4 of the marker tracker: the marker's pose from identified dots (EPnP + refinement),
/// its covariance, and the checks that keep a wrong pose from being reported as valid.

#include "endoscan/marker/marker.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace endoscan::marker {

/// Acceptance limits. Defaults: 5 dots (EPnP needs 4; the fifth is what makes a wrong
/// correspondence visible in the residual), RMS <= 1 px and no dot beyond 2.5 px after up to
/// two outliers are dropped, a 0.1 px floor on the residual sigma (the centroid error of a
/// clean dot; keeps the covariance honest on a lucky frame), the planar flip accepted only
/// when the other solution fits worse by a chi-square of 16 (unless it is within 3 degrees,
/// then either is as good), the marker 20-300 mm away with its face within 80 degrees of the
/// line of sight, and at most 10 mm / 20 degrees of motion per frame while tracking.
struct PoseEstimatorOptions {
  int min_dots = 5;
  double max_rms_px = 1.0;
  double max_dot_residual_px = 2.5;
  int max_outliers = 2;
  double residual_floor_px = 0.1;
  double flip_min_chi2 = 16.0;
  double flip_harmless_deg = 3.0;
  double min_distance_m = 0.02;
  double max_distance_m = 0.3;
  double max_tilt_deg = 80.0;
  double max_jump_m = 0.010;
  double max_jump_deg = 20.0;
};

enum class PoseCheck { kOk, kTooFewDots, kHighResidual, kAmbiguous, kJump };

/// A solved pose. rvec/tvec are OpenCV's (x_camera = R(rvec) x_marker + tvec); the covariance
/// is in ROS order (x, y, z, rotation about x, y, z of the camera frame; m, rad): a perturbed
/// pose is (exp(dtheta) R, t + dt). model_index/pixels are the dots the fit kept.
struct PoseEstimate {
  Eigen::Isometry3d T_camera_marker = Eigen::Isometry3d::Identity();
  cv::Vec3d rvec{0.0, 0.0, 0.0};
  cv::Vec3d tvec{0.0, 0.0, 0.0};
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double rms_px = 0.0;
  int dots_used = 0;
  std::vector<int> model_index;
  std::vector<cv::Point2f> pixels;
  double flip_chi2 = 0.0;       ///< how much worse the planar alternative fits (inf: none)
  double flip_angle_deg = 0.0;  ///< rotation between the two planar solutions
};

struct PoseResult {
  PoseCheck check = PoseCheck::kTooFewDots;
  std::string message;
  PoseEstimate estimate;
  bool ok() const { return check == PoseCheck::kOk; }
};

/// Marker pose from 2D-3D dot correspondences on the raw (distorted) image: EPnP and both
/// planar (IPPE) solutions as starts, each refined by Levenberg-Marquardt
/// (cv::solvePnPRefineLM) with the camera's K and D, the best kept; outlier dots dropped and
/// the fit repeated. A planar target has two poses that explain the image about equally when
/// it is small or far (the "flip": the plate tilted one way or the other); the best
/// rotation-distinct refined solution is that alternative, and the pose is refused unless the
/// chosen one fits clearly better (chi-square), is within a few degrees of it, or the previous
/// frame's pose is clearly nearer one of them. Also refused: high residual, marker behind the
/// camera or facing away, implausible distance, and, given a previous pose, a jump. The
/// covariance comes from the reprojection Jacobian (cv::projectPoints) and the residual
/// variance. Immutable; thread-safe.
class PoseEstimator {
 public:
  PoseEstimator(const Marker& marker, const stereo::CameraCalibration& camera,
                const PoseEstimatorOptions& options = {});

  /// `previous` (may be null): the last valid pose, `frames_since_previous` frames ago (the
  /// jump limits scale with it), for the jump check and the flip.
  PoseResult estimate(const std::vector<int>& model_index, const std::vector<cv::Point2f>& pixels,
                      const Eigen::Isometry3d* previous, int frames_since_previous = 1) const;

  /// Raw pixels of the given model dots at a pose (and the dots' diameters in px there).
  std::vector<cv::Point2f> project(const cv::Vec3d& rvec, const cv::Vec3d& tvec,
                                   const std::vector<int>& model_index,
                                   std::vector<double>* diameter_px = nullptr) const;

  /// ROS-order 6x6 covariance from the 2N x 6 Jacobian d(pixels)/d(rvec, tvec) (CV_64F) and
  /// the residual variance.
  static Eigen::Matrix<double, 6, 6> ros_covariance(const cv::Mat& jacobian_rt,
                                                    const cv::Vec3d& rvec, double sigma2_px2);
  static Eigen::Isometry3d to_isometry(const cv::Vec3d& rvec, const cv::Vec3d& tvec);
  /// Rotation angle between two poses, degrees.
  static double angle_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

  const PoseEstimatorOptions& options() const { return options_; }
  const std::vector<cv::Point3d>& model_points() const { return model_; }

 private:
  struct Fit {
    cv::Vec3d rvec, tvec;
    double ssr_px2 = 0.0;  ///< sum of squared residuals
    double max_px = 0.0;
    int worst = -1;
  };
  struct Correspondences {
    std::vector<int> index;
    std::vector<cv::Point2f> image;
    std::vector<cv::Point3d> object;
  };
  bool fit_dropping_outliers(Correspondences* c, Fit* fit, Fit* flipped) const;
  std::string high_residual(const Fit& fit, std::size_t dots) const;
  std::string jump(const Eigen::Isometry3d& pose, const Eigen::Isometry3d& previous,
                   int frames) const;
  Fit refine(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2f>& image,
             cv::Vec3d rvec, cv::Vec3d tvec) const;
  bool solve(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2f>& image,
             Fit* best, Fit* alternative) const;
  std::string implausible(const Fit& fit) const;
  PoseCheck resolve_flip(std::size_t dots, const Eigen::Isometry3d* previous, Fit* fit,
                         Fit* other, PoseEstimate* estimate, std::string* message) const;
  void fill(const std::vector<cv::Point3d>& object, const Fit& fit, PoseEstimate* out) const;

  PoseEstimatorOptions options_;
  std::vector<cv::Point3d> model_;
  std::vector<double> diameter_m_;
  cv::Matx33d K_;
  cv::Mat D_;
};

}  // namespace endoscan::marker
