#include "endoscan/scan/start_pose.hpp"

#include "option_checks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace endoscan::scan {
namespace {

using core::Status;
using detail::fixed;

constexpr double kMmToM = 1e-3;
/// The reference direction is replaced when it lies this close to the normal.
constexpr double kMinReferenceAngleDeg = 10.0;

double nearest_distance_m(const SurfaceCloud& surface, const Eigen::Vector3d& target_m) {
  if (surface.points_m.cols() == 0) return std::numeric_limits<double>::infinity();
  return (surface.points_m.colwise() - target_m).colwise().norm().minCoeff();
}

/// The pose at `point_m` on the fitted patch, after checking that it faces the camera.
Status pose_on_patch(const SurfacePatch& patch, const Eigen::Vector3d& point_m,
                     const StartPoseOptions& options, StartPose* out) {
  StartPose pose;
  pose.surface_point_m = patch.surface_point_m(point_m);
  pose.normal = patch.normal(point_m);
  const Eigen::Vector3d to_camera = -pose.surface_point_m.normalized();
  pose.view_angle_deg =
      std::acos(std::clamp(pose.normal.dot(to_camera), -1.0, 1.0)) / detail::kDegToRad;
  if (pose.view_angle_deg > 90.0) {
    return Status::error(
        "start pose: the surface normal at the target faces away from the "
        "camera (" +
        fixed(pose.view_angle_deg, 1) +
        " deg from the view "
        "direction); check the cloud's normals or choose another target");
  }
  if (pose.view_angle_deg > options.max_view_angle_deg) {
    return Status::error(
        "start pose: the surface at the target is seen at " + fixed(pose.view_angle_deg, 1) +
        " deg, beyond max_view_angle_deg = " + fixed(options.max_view_angle_deg, 1) +
        "; choose a target facing the camera");
  }
  pose.T_camera_tip = surface_frame(pose.surface_point_m, pose.normal, options.reference_x);
  if (options.T_tip_marker) {
    pose.T_camera_tip = face_marker_to_camera(pose.T_camera_tip, *options.T_tip_marker, &pose.marker_view_angle_deg);
  }
  pose.points_used = patch.inliers();
  pose.residual_mm_rms = patch.residual_mm_rms();
  *out = pose;
  return Status::ok();
}

/// The first surface hit along the ray from the nearest points: the median depth of the
/// candidates within ray_depth_window_mm behind the nearest one.
Status first_hit(const SurfaceCloud& surface, const CameraRay& ray, const StartPoseOptions& options,
                 Eigen::Vector3d* seed_m) {
  const Eigen::Vector3d d = ray.direction.normalized();
  std::vector<double> depths_m;
  for (Eigen::Index i = 0; i < surface.points_m.cols(); ++i) {
    const Eigen::Vector3d v = surface.points_m.col(i) - ray.origin_m;
    const double t = v.dot(d);
    if (t > 0.0 && (v - t * d).norm() <= options.ray_tolerance_mm * kMmToM) depths_m.push_back(t);
  }
  if (depths_m.empty()) {
    return Status::error(
        "start pose: the target is off the surface: no surface point within "
        "ray_tolerance_mm = " +
        fixed(options.ray_tolerance_mm) + " of the ray; click inside the reconstructed area");
  }
  const double nearest_m = *std::min_element(depths_m.begin(), depths_m.end());
  const double window_m = options.ray_depth_window_mm * kMmToM;
  depths_m.erase(std::remove_if(depths_m.begin(), depths_m.end(),
                                [&](double t) { return t > nearest_m + window_m; }),
                 depths_m.end());
  const auto mid = depths_m.begin() + static_cast<std::ptrdiff_t>(depths_m.size() / 2);
  std::nth_element(depths_m.begin(), mid, depths_m.end());
  *seed_m = ray.origin_m + *mid * d;
  return Status::ok();
}

Status check_inputs(const SurfaceCloud& surface, const StartPoseOptions& options, StartPose* out) {
  if (out == nullptr) return Status::error("start pose: no output given (out is null)");
  if (Status s = validate(options); !s) return s;
  if (surface.points_m.cols() == 0) {
    return Status::error("start pose: the surface cloud is empty; reconstruct the surface first");
  }
  return Status::ok();
}

}  // namespace

Status validate(const StartPoseOptions& options) {
  if (Status s = validate(options.patch); !s) return s;
  const char* owner = "start pose";
  if (Status s = detail::check_range(owner, "on_surface_tolerance_mm",
                                     options.on_surface_tolerance_mm, 0.01, 20.0, "mm");
      !s) {
    return s;
  }
  if (Status s = detail::check_range(owner, "ray_tolerance_mm", options.ray_tolerance_mm, 0.01,
                                     10.0, "mm");
      !s) {
    return s;
  }
  if (Status s = detail::check_range(owner, "ray_depth_window_mm", options.ray_depth_window_mm, 0.1,
                                     50.0, "mm");
      !s) {
    return s;
  }
  if (Status s = detail::check_range(owner, "max_view_angle_deg", options.max_view_angle_deg, 1.0,
                                     90.0, "deg");
      !s) {
    return s;
  }
  if (!options.reference_x.allFinite() || options.reference_x.norm() < 1e-9) {
    return Status::error("start pose: reference_x must be a finite, non-zero direction");
  }
  return Status::ok();
}

Eigen::Isometry3d surface_frame(const Eigen::Vector3d& point_m, const Eigen::Vector3d& normal,
                                const Eigen::Vector3d& reference_x) {
  const Eigen::Vector3d z = -normal.normalized();
  Eigen::Vector3d ref = reference_x.normalized();
  if (std::abs(ref.dot(z)) > std::cos(kMinReferenceAngleDeg * detail::kDegToRad)) {
    ref = Eigen::Vector3d::UnitY();
  }
  const Eigen::Vector3d x = (ref - ref.dot(z) * z).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << x, z.cross(x), z;
  T.translation() = point_m;
  return T;
}

Status plan_start_pose(const SurfaceCloud& surface, const Eigen::Vector3d& target_m,
                       const StartPoseOptions& options, StartPose* out) {
  if (Status s = check_inputs(surface, options, out); !s) return s;
  if (!target_m.allFinite()) return Status::error("start pose: the target is not finite");
  const double nearest_m = nearest_distance_m(surface, target_m);
  if (nearest_m > options.on_surface_tolerance_mm * kMmToM) {
    return Status::error(
        "start pose: the target is off the surface: the nearest surface point "
        "is " +
        fixed(nearest_m / kMmToM) +
        " mm away (on_surface_tolerance_mm = " + fixed(options.on_surface_tolerance_mm) + ")");
  }
  SurfacePatch patch;
  if (Status s = SurfacePatch::fit(surface, target_m, options.patch, &patch); !s) return s;
  return pose_on_patch(patch, target_m, options, out);
}

Status plan_start_pose(const SurfaceCloud& surface, const CameraRay& ray,
                       const StartPoseOptions& options, StartPose* out) {
  if (Status s = check_inputs(surface, options, out); !s) return s;
  if (!ray.origin_m.allFinite() || !ray.direction.allFinite() || ray.direction.norm() < 1e-12) {
    return Status::error("start pose: the camera ray is not finite or has no direction");
  }
  Eigen::Vector3d hit_m;
  if (Status s = first_hit(surface, ray, options, &hit_m); !s) return s;
  SurfacePatch patch;
  for (int pass = 0; pass < 2; ++pass) {  // the second fit is centred on the first intersection
    if (Status s = SurfacePatch::fit(surface, hit_m, options.patch, &patch); !s) return s;
    if (!patch.intersect(ray, &hit_m)) {
      return Status::error(
          "start pose: the ray runs along the surface near the target and does "
          "not cross the fitted patch; choose a target facing the camera");
    }
  }
  return pose_on_patch(patch, hit_m, options, out);
}

Eigen::Isometry3d face_marker_to_camera(const Eigen::Isometry3d& T_camera_tip, const Eigen::Isometry3d& T_tip_marker,
                                        double* view_angle_deg) {
  Eigen::Isometry3d best = T_camera_tip;
  double best_cos = -2.0;
  for (int deg = 0; deg < 360; ++deg) {
    const Eigen::Isometry3d turned = T_camera_tip * Eigen::AngleAxisd(deg * detail::kDegToRad, Eigen::Vector3d::UnitZ());
    const Eigen::Isometry3d T_camera_marker = turned * T_tip_marker;
    const double cos_view = T_camera_marker.linear().col(2).dot(-T_camera_marker.translation().normalized());
    if (cos_view <= best_cos) continue;
    best_cos = cos_view;
    best = turned;
  }
  if (view_angle_deg != nullptr) *view_angle_deg = std::acos(std::clamp(best_cos, -1.0, 1.0)) / detail::kDegToRad;
  return best;
}

}  // namespace endoscan::scan
