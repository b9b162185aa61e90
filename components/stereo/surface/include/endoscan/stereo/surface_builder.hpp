#pragma once
/// @file surface_builder.hpp
/// From a disparity map of a rectified pair to the surface cloud with normals.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/surface_cloud.hpp"

#include <opencv2/core.hpp>

namespace endoscan::stereo {

/// Options of SurfaceBuilder. Defaults suit the laparoscope at 3-15 cm: every fourth pixel
/// (about 26 000 points from 720x576, a point every 0.35 mm at 7 cm, finer than the probe's
/// 0.6 mm field of view), a 2 mm tangent-plane neighbourhood (about 100 neighbours at that
/// density: enough to average out disparity noise without rounding off the tissue's folds,
/// and a cost that grows with neighbours x points, so denser strides need a smaller radius).
struct SurfaceOptions {
  int stride_px = 4;               ///< take every n-th pixel along rows and columns (1..16)
  double depth_min_m = 0.01;       ///< points nearer than this are dropped
  double depth_max_m = 0.30;       ///< points farther than this are dropped
  double normal_radius_m = 0.002;  ///< neighbourhood of the tangent-plane fit
  int normal_min_neighbours = 6;   ///< fewer neighbours: the point is dropped (no normal)
};

/// Turns a disparity map into 3D points with cv::reprojectImageTo3D and the stereo pair's Q
/// matrix, then fits a tangent plane to each point's neighbourhood with NormalEstimation's
/// own routine (pcl::computePointNormal, Rusu's least-squares plane: the normal is the
/// eigenvector of the smallest eigenvalue of the neighbourhood covariance) and turns each
/// normal toward the camera's optical centre (pcl::flipNormalTowardsViewpoint).
/// Points without enough neighbours for a plane are dropped rather than given a guessed
/// normal. Stateless apart from its options; safe to share between threads.
class SurfaceBuilder {
 public:
  explicit SurfaceBuilder(const SurfaceOptions& options = {});

  /// Checks the options; the message names the field.
  static core::Status validate(const SurfaceOptions& options);

  /// disparity_px: CV_32F, left rectified image, 0 (or less) where invalid.
  /// left_rect: the rectified left image (bgr8 or mono8), same size, for the colours.
  /// Q: the 4x4 reprojection matrix of the rectified pair (cv::stereoRectify's).
  core::Status build(const cv::Mat& disparity_px, const cv::Mat& left_rect, const cv::Matx44d& Q,
                     SurfaceCloud* cloud) const;

  const SurfaceOptions& options() const { return options_; }

 private:
  void collect_points(const cv::Mat& xyz, const cv::Mat& disparity_px, const cv::Mat& left_rect,
                      SurfaceCloud* cloud) const;
  void estimate_normals(SurfaceCloud* cloud) const;

  SurfaceOptions options_;
};

/// Q for an ideal rectified pair: focal length f (px), principal point (cx, cy) of the left
/// rectified camera, cx_right of the right one, and the baseline (m, positive).
cv::Matx44d make_q_matrix(double f_px, double cx_px, double cy_px, double cx_right_px,
                          double baseline_m);

}  // namespace endoscan::stereo
