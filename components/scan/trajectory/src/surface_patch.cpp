#include "endoscan/scan/surface_patch.hpp"

#include "option_checks.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace endoscan::scan {
namespace {

using core::Status;
using detail::fixed;

constexpr double kMmToM = 1e-3;
constexpr int kMaxRobustIterations = 5;
/// Below this the robust sigma of a noiseless cloud would reject rounding noise as outliers.
constexpr double kMinSigmaM = 1e-7;

Status check_cloud(const SurfaceCloud& cloud) {
  if (cloud.points_m.cols() == 0) {
    return Status::error("surface: the cloud is empty; reconstruct the surface first");
  }
  if (cloud.normals.cols() != cloud.points_m.cols()) {
    return Status::error("surface: " + std::to_string(cloud.points_m.cols()) + " points but " +
                         std::to_string(cloud.normals.cols()) + " normals; every point needs one");
  }
  if (!cloud.points_m.allFinite() || !cloud.normals.allFinite()) {
    return Status::error("surface: the cloud has non-finite points or normals; drop them first");
  }
  return Status::ok();
}

/// The plane through the points' centroid with z along the smallest principal axis (turned to
/// agree with `hint`) and x along the largest. False for a line-like or single-point set.
bool plane_frame(const Eigen::Matrix3Xd& points, const Eigen::Vector3d& hint,
                 Eigen::Isometry3d* T) {
  const Eigen::Vector3d centroid = points.rowwise().mean();
  const Eigen::Matrix3Xd centred = points.colwise() - centroid;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(centred * centred.transpose());
  if (eig.info() != Eigen::Success || eig.eigenvalues()(1) <= 1e-9 * eig.eigenvalues()(2)) {
    return false;
  }
  Eigen::Vector3d z = eig.eigenvectors().col(0);
  if (z.dot(hint) < 0.0) z = -z;
  const Eigen::Vector3d x = eig.eigenvectors().col(2);
  T->setIdentity();
  T->linear() << x, z.cross(x), z;
  T->translation() = centroid;
  return true;
}

/// Least-squares height field z = c0 + c1 x + c2 y (+ c3 x^2 + c4 xy + c5 y^2) in the patch frame.
Eigen::Matrix<double, 6, 1> fit_height(const Eigen::Matrix3Xd& local, bool quadric) {
  const Eigen::Index terms = quadric ? 6 : 3;
  Eigen::MatrixXd A(local.cols(), terms);
  for (Eigen::Index i = 0; i < local.cols(); ++i) {
    const double x = local(0, i);
    const double y = local(1, i);
    A.row(i).head<3>() << 1.0, x, y;
    if (quadric) A.row(i).tail<3>() << x * x, x * y, y * y;
  }
  Eigen::Matrix<double, 6, 1> coeffs = Eigen::Matrix<double, 6, 1>::Zero();
  coeffs.head(terms) = A.colPivHouseholderQr().solve(local.row(2).transpose());
  return coeffs;
}

double robust_sigma_m(std::vector<double> abs_residuals) {
  if (abs_residuals.empty()) return kMinSigmaM;
  const auto mid = abs_residuals.begin() + static_cast<std::ptrdiff_t>(abs_residuals.size() / 2);
  std::nth_element(abs_residuals.begin(), mid, abs_residuals.end());
  return std::max(kMinSigmaM, 1.4826 * *mid);
}

double rms(const std::vector<double>& values) {
  double sq_sum = 0.0;
  for (const double v : values) sq_sum += v * v;
  return values.empty() ? 0.0 : std::sqrt(sq_sum / static_cast<double>(values.size()));
}

Eigen::Matrix3Xd gather(const Eigen::Matrix3Xd& points, const std::vector<bool>& mask) {
  const auto n = static_cast<Eigen::Index>(std::count(mask.begin(), mask.end(), true));
  Eigen::Matrix3Xd out(3, n);
  Eigen::Index j = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) out.col(j++) = points.col(static_cast<Eigen::Index>(i));
  }
  return out;
}

Status too_few(std::size_t found, const SurfacePatchOptions& options, const char* what) {
  return Status::error("surface: only " + std::to_string(found) + " points " + what +
                       " within fit_radius_mm = " + fixed(options.fit_radius_mm) +
                       " of the target (need min_points = " + std::to_string(options.min_points) +
                       "); choose a target inside the reconstructed area or widen the radius");
}

}  // namespace

CameraRay CameraRay::from_pixel(double u_px, double v_px, double fx_px, double fy_px, double cx_px,
                                double cy_px) {
  CameraRay ray;
  ray.direction = Eigen::Vector3d((u_px - cx_px) / fx_px, (v_px - cy_px) / fy_px, 1.0).normalized();
  return ray;
}

Status validate(const SurfacePatchOptions& options) {
  if (Status s = detail::check_range("surface patch", "fit_radius_mm", options.fit_radius_mm, 0.2,
                                     20.0, "mm");
      !s) {
    return s;
  }
  if (options.min_points < 6) {
    return Status::error("surface patch: min_points = " + std::to_string(options.min_points) +
                         " is below 6 (a quadric has 6 coefficients)");
  }
  return detail::check_range("surface patch", "outlier_threshold_sigma",
                             options.outlier_threshold_sigma, 1.5, 10.0, "sigma");
}

Status SurfacePatch::fit(const SurfaceCloud& cloud, const Eigen::Vector3d& centre_m,
                         const SurfacePatchOptions& options, SurfacePatch* out) {
  if (out == nullptr) return Status::error("surface patch: no output given (out is null)");
  if (Status s = validate(options); !s) return s;
  if (Status s = check_cloud(cloud); !s) return s;
  if (!centre_m.allFinite()) return Status::error("surface patch: the target is not finite");
  SurfacePatch patch;
  patch.radius_m_ = options.fit_radius_mm * kMmToM;
  Eigen::Vector3d hint = Eigen::Vector3d::Zero();
  const Eigen::Matrix3Xd points = select_near(cloud, centre_m, patch.radius_m_, &hint);
  if (points.cols() < options.min_points) {
    return too_few(static_cast<std::size_t>(points.cols()), options, "of the surface");
  }
  if (Status s = patch.fit_robustly(points, hint, options); !s) return s;
  *out = patch;
  return Status::ok();
}

Eigen::Matrix3Xd SurfacePatch::select_near(const SurfaceCloud& cloud,
                                           const Eigen::Vector3d& centre_m, double radius_m,
                                           Eigen::Vector3d* normal_sum) {
  std::vector<Eigen::Index> near;
  for (Eigen::Index i = 0; i < cloud.points_m.cols(); ++i) {
    if ((cloud.points_m.col(i) - centre_m).norm() <= radius_m) near.push_back(i);
  }
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(near.size()));
  for (std::size_t j = 0; j < near.size(); ++j) {
    points.col(static_cast<Eigen::Index>(j)) = cloud.points_m.col(near[j]);
    *normal_sum += cloud.normals.col(near[j]);
  }
  return points;
}

// Fit, drop the points beyond outlier_threshold_sigma robust sigmas, refit (frame and height
// field both), until the inlier set stops changing.
Status SurfacePatch::fit_robustly(const Eigen::Matrix3Xd& points, const Eigen::Vector3d& hint,
                                  const SurfacePatchOptions& options) {
  std::vector<bool> mask(static_cast<std::size_t>(points.cols()), true);
  for (int iteration = 0; iteration < kMaxRobustIterations; ++iteration) {
    const Eigen::Matrix3Xd inliers = gather(points, mask);
    if (inliers.cols() < options.min_points) {
      return too_few(static_cast<std::size_t>(inliers.cols()), options, "left after outliers");
    }
    if (!plane_frame(inliers, hint, &T_camera_patch_)) {
      return Status::error(
          "surface patch: the points near the target lie on a line or a point; "
          "the surface there is not reconstructed well enough to fit a plane");
    }
    coeffs_ = fit_height(T_camera_patch_.inverse() * inliers, options.curvature_correction);
    inliers_ = static_cast<int>(inliers.cols());
    const std::vector<double> residuals = abs_residuals_m(points);
    std::vector<double> kept;
    for (std::size_t j = 0; j < mask.size(); ++j) {
      if (mask[j]) kept.push_back(residuals[j]);
    }
    residual_mm_rms_ = rms(kept) / kMmToM;
    const double limit_m = options.outlier_threshold_sigma * robust_sigma_m(kept);
    std::vector<bool> next(mask.size());
    for (std::size_t j = 0; j < mask.size(); ++j) next[j] = residuals[j] <= limit_m;
    if (next == mask) break;
    mask = next;
  }
  return Status::ok();
}

std::vector<double> SurfacePatch::abs_residuals_m(const Eigen::Matrix3Xd& points) const {
  const Eigen::Matrix3Xd local = T_camera_patch_.inverse() * points;
  std::vector<double> residuals(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < local.cols(); ++i) {
    residuals[static_cast<std::size_t>(i)] =
        std::abs(local(2, i) - height_m(local(0, i), local(1, i)));
  }
  return residuals;
}

double SurfacePatch::height_m(double x_m, double y_m) const {
  return coeffs_(0) + coeffs_(1) * x_m + coeffs_(2) * y_m + coeffs_(3) * x_m * x_m +
         coeffs_(4) * x_m * y_m + coeffs_(5) * y_m * y_m;
}

Eigen::Vector2d SurfacePatch::gradient(double x_m, double y_m) const {
  return {coeffs_(1) + 2.0 * coeffs_(3) * x_m + coeffs_(4) * y_m,
          coeffs_(2) + coeffs_(4) * x_m + 2.0 * coeffs_(5) * y_m};
}

Eigen::Vector3d SurfacePatch::surface_point_m(const Eigen::Vector3d& p_m) const {
  const Eigen::Vector3d q = T_camera_patch_.inverse() * p_m;
  return T_camera_patch_ * Eigen::Vector3d(q.x(), q.y(), height_m(q.x(), q.y()));
}

Eigen::Vector3d SurfacePatch::normal(const Eigen::Vector3d& p_m) const {
  const Eigen::Vector3d q = T_camera_patch_.inverse() * p_m;
  const Eigen::Vector2d g = gradient(q.x(), q.y());
  return T_camera_patch_.linear() * Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}

bool SurfacePatch::intersect(const CameraRay& ray, Eigen::Vector3d* hit_m) const {
  const Eigen::Vector3d o = T_camera_patch_.inverse() * ray.origin_m;
  const Eigen::Vector3d d = T_camera_patch_.linear().transpose() * ray.direction.normalized();
  // Newton on g(t) = o_z + t d_z - h(o_xy + t d_xy), started at the tangent plane's hit.
  const double plane_slope = d.z() - coeffs_(1) * d.x() - coeffs_(2) * d.y();
  if (std::abs(plane_slope) < 1e-9) return false;
  double t = (coeffs_(0) + coeffs_(1) * o.x() + coeffs_(2) * o.y() - o.z()) / plane_slope;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const double x = o.x() + t * d.x();
    const double y = o.y() + t * d.y();
    const Eigen::Vector2d g = gradient(x, y);
    const double slope = d.z() - g.x() * d.x() - g.y() * d.y();
    if (std::abs(slope) < 1e-9) return false;
    const double step = (o.z() + t * d.z() - height_m(x, y)) / slope;
    t -= step;
    if (std::abs(step) < 1e-12) break;
  }
  const Eigen::Vector3d q = o + t * d;
  if (t <= 0.0 || !q.allFinite() || q.head<2>().norm() > 1.5 * radius_m_) return false;
  *hit_m = T_camera_patch_ * q;
  return true;
}

}  // namespace endoscan::scan
