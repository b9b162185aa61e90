#include "endoscan/marker/pose_estimator.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace endoscan::marker {
namespace {

constexpr double kRadToDeg = 180.0 / CV_PI;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

/// SO(3) left Jacobian: Exp(phi + d) = Exp(J_l(phi) d) Exp(phi) to first order, so a
/// covariance of rvec maps to one of rotations about the camera's axes.
Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d k = skew(phi);
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * k;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * k +
         (theta - std::sin(theta)) / (t2 * theta) * k * k;
}

std::string fixed(double value, int digits = 2) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << value;
  return out.str();
}

}  // namespace

PoseEstimator::PoseEstimator(const Marker& marker, const stereo::CameraCalibration& camera,
                             const PoseEstimatorOptions& options)
    : options_(options), K_(camera.K), D_(cv::Mat(camera.D, true)) {
  for (const MarkerDot& dot : marker.dots()) {
    model_.emplace_back(dot.x_m, dot.y_m, 0.0);
    diameter_m_.push_back(dot.diameter_m);
  }
}

Eigen::Isometry3d PoseEstimator::to_isometry(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d rotation;
  cv::cv2eigen(R, rotation);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation;
  T.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return T;
}

double PoseEstimator::angle_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * kRadToDeg;
}

std::vector<cv::Point2f> PoseEstimator::project(const cv::Vec3d& rvec, const cv::Vec3d& tvec,
                                                const std::vector<int>& model_index,
                                                std::vector<double>* diameter_px) const {
  std::vector<cv::Point3d> object;
  object.reserve(model_index.size());
  for (int j : model_index) object.push_back(model_[j]);
  std::vector<cv::Point2d> image;
  if (!object.empty()) cv::projectPoints(object, rvec, tvec, K_, D_, image);
  if (diameter_px != nullptr) {
    const Eigen::Isometry3d T = to_isometry(rvec, tvec);
    const double focal = std::sqrt(K_(0, 0) * K_(1, 1));
    diameter_px->clear();
    for (int j : model_index) {
      const double z = (T * Eigen::Vector3d(model_[j].x, model_[j].y, 0.0)).z();
      diameter_px->push_back(focal * diameter_m_[j] / std::max(z, 1e-6));
    }
  }
  return {image.begin(), image.end()};
}

PoseEstimator::Fit PoseEstimator::refine(const std::vector<cv::Point3d>& object,
                                         const std::vector<cv::Point2f>& image, cv::Vec3d rvec,
                                         cv::Vec3d tvec) const {
  cv::solvePnPRefineLM(object, image, K_, D_, rvec, tvec);
  Fit fit{rvec, tvec};
  std::vector<cv::Point2d> projected;
  cv::projectPoints(object, rvec, tvec, K_, D_, projected);
  for (std::size_t i = 0; i < object.size(); ++i) {
    const double e = std::hypot(projected[i].x - image[i].x, projected[i].y - image[i].y);
    fit.ssr_px2 += e * e;
    if (e > fit.max_px) {
      fit.max_px = e;
      fit.worst = static_cast<int>(i);
    }
  }
  return fit;
}

bool PoseEstimator::solve(const std::vector<cv::Point3d>& object,
                          const std::vector<cv::Point2f>& image, Fit* best,
                          Fit* alternative) const {
  // EPnP, and both planar (IPPE) solutions: LM from EPnP alone can settle in the flipped
  // minimum. The best after refinement wins; the best rotation-distinct one is the flip.
  std::vector<cv::Mat> rvecs, tvecs;
  cv::solvePnPGeneric(object, image, K_, D_, rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
  cv::Vec3d rvec, tvec;
  if (cv::solvePnP(object, image, K_, D_, rvec, tvec, false, cv::SOLVEPNP_EPNP)) {
    rvecs.emplace_back(rvec, true);
    tvecs.emplace_back(tvec, true);
  }
  std::vector<Fit> fits;
  for (std::size_t k = 0; k < rvecs.size(); ++k) {
    Fit fit = refine(object, image, cv::Vec3d(rvecs[k]), cv::Vec3d(tvecs[k]));
    if (std::isfinite(fit.ssr_px2)) fits.push_back(fit);
  }
  if (fits.empty()) return false;
  *best = *std::min_element(fits.begin(), fits.end(),
                            [](const Fit& x, const Fit& y) { return x.ssr_px2 < y.ssr_px2; });
  alternative->ssr_px2 = std::numeric_limits<double>::infinity();
  const Eigen::Isometry3d chosen = to_isometry(best->rvec, best->tvec);
  for (const Fit& fit : fits) {
    const bool distinct =
        angle_deg(chosen, to_isometry(fit.rvec, fit.tvec)) > options_.flip_harmless_deg;
    if (distinct && fit.ssr_px2 < alternative->ssr_px2 && implausible(fit).empty()) {
      *alternative = fit;
    }
  }
  return true;
}

std::string PoseEstimator::implausible(const Fit& fit) const {
  const double distance = cv::norm(fit.tvec);
  if (fit.tvec[2] <= 0.0) return "pose puts the marker behind the camera";
  if (distance < options_.min_distance_m || distance > options_.max_distance_m) {
    return "pose puts the marker " + fixed(distance * 1e3, 1) + " mm away, outside [" +
           fixed(options_.min_distance_m * 1e3, 0) + ", " +
           fixed(options_.max_distance_m * 1e3, 0) + "] mm";
  }
  cv::Matx33d R;
  cv::Rodrigues(fit.rvec, R);
  const double facing = -cv::Vec3d(R(0, 2), R(1, 2), R(2, 2)).dot(fit.tvec) / distance;
  if (facing < std::cos(options_.max_tilt_deg / kRadToDeg)) {
    return "pose turns the marker's face " + fixed(std::acos(std::clamp(facing, -1.0, 1.0)) * kRadToDeg, 0) +
           " deg from the line of sight (limit " + fixed(options_.max_tilt_deg, 0) + ")";
  }
  return {};
}

PoseResult PoseEstimator::estimate(const std::vector<int>& model_index,
                                   const std::vector<cv::Point2f>& pixels,
                                   const Eigen::Isometry3d* previous,
                                   int frames_since_previous) const {
  PoseResult result;
  Correspondences c{model_index, pixels, {}};
  for (int j : c.index) c.object.push_back(model_[j]);
  Fit fit, flipped;
  if (static_cast<int>(c.object.size()) < options_.min_dots ||
      !fit_dropping_outliers(&c, &fit, &flipped)) {
    result.check = PoseCheck::kTooFewDots;
    result.message = std::to_string(c.object.size()) + " usable dots, need " +
                     std::to_string(options_.min_dots);
    return result;
  }
  if (result.message = high_residual(fit, c.object.size()); !result.message.empty()) {
    result.check = PoseCheck::kHighResidual;
    return result;
  }
  result.estimate.model_index = c.index;
  result.estimate.pixels = c.image;
  result.check =
      resolve_flip(c.object.size(), previous, &fit, &flipped, &result.estimate, &result.message);
  if (result.check != PoseCheck::kOk) return result;
  if (result.message = implausible(fit); !result.message.empty()) {
    result.check = PoseCheck::kAmbiguous;
    result.message += ": wrong correspondences, refusing";
    return result;
  }
  fill(c.object, fit, &result.estimate);
  if (previous != nullptr) {
    result.message = jump(result.estimate.T_camera_marker, *previous, frames_since_previous);
    if (!result.message.empty()) result.check = PoseCheck::kJump;
  }
  return result;
}

bool PoseEstimator::fit_dropping_outliers(Correspondences* c, Fit* fit, Fit* flipped) const {
  if (!solve(c->object, c->image, fit, flipped)) return false;
  for (int drop = 0; drop < options_.max_outliers && fit->max_px > options_.max_dot_residual_px &&
                     static_cast<int>(c->object.size()) > options_.min_dots;
       ++drop) {
    c->object.erase(c->object.begin() + fit->worst);
    c->image.erase(c->image.begin() + fit->worst);
    c->index.erase(c->index.begin() + fit->worst);
    if (!solve(c->object, c->image, fit, flipped)) return false;
  }
  return true;
}

std::string PoseEstimator::high_residual(const Fit& fit, std::size_t dots) const {
  const double rms = std::sqrt(fit.ssr_px2 / static_cast<double>(dots));
  if (rms <= options_.max_rms_px && fit.max_px <= options_.max_dot_residual_px) return {};
  return "reprojection RMS " + fixed(rms) + " px, worst dot " + fixed(fit.max_px) +
         " px (limits " + fixed(options_.max_rms_px) + ", " +
         fixed(options_.max_dot_residual_px) + "): dots misplaced or misidentified";
}

std::string PoseEstimator::jump(const Eigen::Isometry3d& pose, const Eigen::Isometry3d& previous,
                                int frames) const {
  const double scale = std::max(1, frames);
  const double moved_m = (pose.translation() - previous.translation()).norm();
  const double turned_deg = angle_deg(pose, previous);
  if (moved_m <= scale * options_.max_jump_m && turned_deg <= scale * options_.max_jump_deg) {
    return {};
  }
  return "pose jumped " + fixed(moved_m * 1e3, 1) + " mm / " + fixed(turned_deg, 1) + " deg in " +
         std::to_string(frames) + " frame(s) (limits " + fixed(options_.max_jump_m * 1e3, 1) +
         " mm / " + fixed(options_.max_jump_deg, 1) + " deg a frame)";
}

PoseCheck PoseEstimator::resolve_flip(std::size_t dots, const Eigen::Isometry3d* previous,
                                      Fit* fit, Fit* other, PoseEstimate* estimate,
                                      std::string* message) const {
  estimate->flip_chi2 = std::numeric_limits<double>::infinity();
  if (!std::isfinite(other->ssr_px2)) return PoseCheck::kOk;
  const double dof = std::max(1.0, 2.0 * static_cast<double>(dots) - 6.0);
  const double floor2 = options_.residual_floor_px * options_.residual_floor_px;
  const double chi2 = (other->ssr_px2 - fit->ssr_px2) / std::max(fit->ssr_px2 / dof, floor2);
  const Eigen::Isometry3d a = to_isometry(fit->rvec, fit->tvec);
  const Eigen::Isometry3d b = to_isometry(other->rvec, other->tvec);
  estimate->flip_chi2 = chi2;
  estimate->flip_angle_deg = angle_deg(a, b);
  if (chi2 >= options_.flip_min_chi2) return PoseCheck::kOk;
  // The image cannot tell the two apart; the previous pose can if it is clearly nearer one
  // (the two distances differ by at most the angle between the solutions).
  if (previous != nullptr) {
    const double to_a = angle_deg(a, *previous), to_b = angle_deg(b, *previous);
    if (std::abs(to_a - to_b) >= 0.5 * estimate->flip_angle_deg) {
      if (to_b < to_a) std::swap(*other, *fit);
      return PoseCheck::kOk;
    }
  }
  *message = "two mirror-image poses " + fixed(estimate->flip_angle_deg, 0) +
             " deg apart fit the dots almost equally (chi2 difference " + fixed(chi2, 1) + " < " +
             fixed(options_.flip_min_chi2, 1) + "): marker too small or far to tell its tilt";
  return PoseCheck::kAmbiguous;
}

void PoseEstimator::fill(const std::vector<cv::Point3d>& object, const Fit& fit,
                         PoseEstimate* out) const {
  out->rvec = fit.rvec;
  out->tvec = fit.tvec;
  out->T_camera_marker = to_isometry(fit.rvec, fit.tvec);
  out->dots_used = static_cast<int>(object.size());
  out->rms_px = std::sqrt(fit.ssr_px2 / static_cast<double>(object.size()));
  std::vector<cv::Point2d> projected;
  cv::Mat jacobian;
  cv::projectPoints(object, fit.rvec, fit.tvec, K_, D_, projected, jacobian);
  const double dof = std::max(1.0, 2.0 * static_cast<double>(object.size()) - 6.0);
  const double floor2 = options_.residual_floor_px * options_.residual_floor_px;
  out->covariance = ros_covariance(jacobian.colRange(0, 6), fit.rvec,
                                   std::max(fit.ssr_px2 / dof, floor2));
}

Eigen::Matrix<double, 6, 6> PoseEstimator::ros_covariance(const cv::Mat& jacobian_rt,
                                                          const cv::Vec3d& rvec,
                                                          double sigma2_px2) {
  Eigen::MatrixXd J;
  cv::cv2eigen(jacobian_rt, J);
  const Eigen::Matrix<double, 6, 6> info = J.transpose() * J;
  const Eigen::Matrix<double, 6, 6> cov_rt = sigma2_px2 * info.inverse();  // (rvec, tvec)
  // (rvec, tvec) -> ROS (t, theta): theta = J_l(rvec) d rvec.
  Eigen::Matrix<double, 6, 6> G = Eigen::Matrix<double, 6, 6>::Zero();
  G.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity();
  G.block<3, 3>(3, 0) = left_jacobian(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]));
  return G * cov_rt * G.transpose();
}

}  // namespace endoscan::marker
