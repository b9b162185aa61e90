#pragma once
/// @file surface_patch.hpp
/// The reconstructed surface as the planner sees it, and a robust local fit of it.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace endoscan::scan {

/// Surface points in the camera frame (metres) with unit normals pointing toward the camera,
/// one column each (filled from /surface/points).
struct SurfaceCloud {
  Eigen::Matrix3Xd points_m;
  Eigen::Matrix3Xd normals;
};

/// A viewing ray in the camera frame; direction need not be unit length.
struct CameraRay {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();

  /// The ray through pixel (u, v) of a pinhole camera at the frame's origin (rectified left
  /// image: the camera looks along +z, x right, y down).
  static CameraRay from_pixel(double u_px, double v_px, double fx_px, double fy_px, double cx_px,
                              double cy_px);
};

/// How a patch is fitted around a point.
struct SurfacePatchOptions {
  /// Points within this distance of the centre are fitted (default 3 mm, range 0.2-20).
  /// Larger averages more noise; on a curved surface the quadric term keeps it unbiased.
  double fit_radius_mm = 3.0;
  /// Fewer points within the radius (after outlier removal) is an error (default 20, >= 6).
  int min_points = 20;
  /// Points whose height residual exceeds this many robust sigmas (1.4826 MAD) are dropped
  /// and the fit repeated (default 3, range 1.5-10): stereo outliers do not tilt the normal.
  double outlier_threshold_sigma = 3.0;
  /// Fit a quadric height field (true, default) rather than a plane, so that curvature does
  /// not bias the surface point (a plane over radius r on a sphere of radius R sits r^2/4R low).
  bool curvature_correction = true;
};

/// Fails with a message naming the field when an option is out of range.
core::Status validate(const SurfacePatchOptions& options);

/// A local height field h(x, y) over a robustly fitted plane: the patch frame has its origin at
/// the inliers' centroid and z along the plane normal, oriented like the cloud's normals
/// (toward the camera). Fit once, then query points, normals and ray intersections near it.
class SurfacePatch {
 public:
  /// Fits the points within options.fit_radius_mm of centre_m. Errors: bad cloud (sizes,
  /// non-finite), too few points, a degenerate (line-like) neighbourhood.
  static core::Status fit(const SurfaceCloud& cloud, const Eigen::Vector3d& centre_m,
                          const SurfacePatchOptions& options, SurfacePatch* out);

  /// The surface point over (or under) p_m, along the patch normal.
  Eigen::Vector3d surface_point_m(const Eigen::Vector3d& p_m) const;
  /// The unit surface normal (toward the camera side) over p_m.
  Eigen::Vector3d normal(const Eigen::Vector3d& p_m) const;
  /// The first intersection of the ray with the height field near the patch; false if the ray
  /// runs parallel to it or the intersection leaves the fitted radius.
  bool intersect(const CameraRay& ray, Eigen::Vector3d* hit_m) const;

  int inliers() const { return inliers_; }
  double residual_mm_rms() const { return residual_mm_rms_; }

 private:
  static Eigen::Matrix3Xd select_near(const SurfaceCloud& cloud, const Eigen::Vector3d& centre_m,
                                      double radius_m, Eigen::Vector3d* normal_sum);
  core::Status fit_robustly(const Eigen::Matrix3Xd& points, const Eigen::Vector3d& hint,
                            const SurfacePatchOptions& options);
  std::vector<double> abs_residuals_m(const Eigen::Matrix3Xd& points) const;
  double height_m(double x_m, double y_m) const;
  Eigen::Vector2d gradient(double x_m, double y_m) const;

  Eigen::Isometry3d T_camera_patch_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 1> coeffs_ = Eigen::Matrix<double, 6, 1>::Zero();  ///< 1 x y x2 xy y2
  double radius_m_ = 0.0;
  int inliers_ = 0;
  double residual_mm_rms_ = 0.0;
};

}  // namespace endoscan::scan
