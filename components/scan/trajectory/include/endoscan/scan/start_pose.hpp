#pragma once
/// @file start_pose.hpp
/// The pose the probe tip starts a local scan from: on the surface at the target, normal to it.
///
/// Convention: the probe looks along +z_D (as the marker calibration's T_M^D), so the start
/// pose's z_D is the INWARD normal, into the tissue, i.e. minus the surface normal, which
/// points toward the camera. x_D is a reference direction (camera +x by default) projected on
/// the tangent plane, y_D = z_D x x_D; the local patterns run in x_D, y_D.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/surface_patch.hpp"

#include <Eigen/Geometry>

#include <optional>

namespace endoscan::scan {

/// Where and how strictly a target is placed on the surface.
struct StartPoseOptions {
  SurfacePatchOptions patch;
  /// A 3D target farther than this from every surface point is off the surface
  /// (default 1 mm, range 0.01-20).
  double on_surface_tolerance_mm = 1.0;
  /// Points within this distance of a camera ray are its candidate hits (default 0.5 mm,
  /// range 0.01-10); of them, those within ray_depth_window_mm behind the nearest one form
  /// the hit, so a surface farther along the ray (behind a fold) is not averaged in.
  double ray_tolerance_mm = 0.5;
  double ray_depth_window_mm = 3.0;  ///< range 0.1-50
  /// The normal must be within this angle of the direction to the camera (default 80 deg,
  /// range 1-90): beyond it the surface is seen too obliquely to trust; beyond 90 deg it
  /// faces away from the camera.
  double max_view_angle_deg = 80.0;
  /// Projected on the tangent plane to give x_D (camera frame; default camera +x). When it
  /// is within 10 deg of the normal, camera +y is used instead.
  Eigen::Vector3d reference_x = Eigen::Vector3d::UnitX();
  /// T_D^M, the tracked marker in the probe-tip frame (the probe-tip calibration's T_M^D
  /// inverted). When set, the start pose's rotation about the normal is the whole degree
  /// that turns the marker's face (+z_M) most directly toward the camera, so the tracker
  /// sees it at the start and on the way there; reference_x is then unused.
  std::optional<Eigen::Isometry3d> T_tip_marker;
};

core::Status validate(const StartPoseOptions& options);

/// The start pose and how it was found.
struct StartPose {
  Eigen::Isometry3d T_camera_tip = Eigen::Isometry3d::Identity();  ///< T_C^D
  Eigen::Vector3d surface_point_m = Eigen::Vector3d::Zero();       ///< = the translation
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< outward, toward the camera (= -z_D)
  double view_angle_deg = 0.0;   ///< between the normal and the direction to the camera
  /// Between the marker's face and the direction to the camera; -1 without T_tip_marker.
  double marker_view_angle_deg = -1.0;
  int points_used = 0;           ///< inliers of the local fit
  double residual_mm_rms = 0.0;  ///< of the local fit
};

/// The start pose at a 3D target (camera frame, metres). Errors: bad options or cloud, the
/// target off the surface, too few points around it, the normal facing away from the camera
/// (or beyond max_view_angle_deg). `out` is written only on success.
core::Status plan_start_pose(const SurfaceCloud& surface, const Eigen::Vector3d& target_m,
                             const StartPoseOptions& options, StartPose* out);

/// The start pose where a camera ray (a clicked pixel) meets the surface: the nearest points
/// to the ray give a first hit, a local fit around it is intersected with the ray (twice, the
/// second fit centred on the first intersection). Errors as above, and a ray that misses.
core::Status plan_start_pose(const SurfaceCloud& surface, const CameraRay& ray,
                             const StartPoseOptions& options, StartPose* out);

/// `T_camera_tip` turned about its z_D by the whole degree that points the marker's face
/// (+z_M of T_camera_tip * T_tip_marker) most directly at the camera's centre; that angle
/// in `view_angle_deg` if given.
Eigen::Isometry3d face_marker_to_camera(const Eigen::Isometry3d& T_camera_tip, const Eigen::Isometry3d& T_tip_marker,
                                        double* view_angle_deg = nullptr);

/// T_C^D with z_D = -normal and x_D from `reference_x` projected on the tangent plane.
Eigen::Isometry3d surface_frame(const Eigen::Vector3d& point_m, const Eigen::Vector3d& normal,
                                const Eigen::Vector3d& reference_x);

}  // namespace endoscan::scan
