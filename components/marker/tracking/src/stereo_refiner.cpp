#include "endoscan/marker/stereo_refiner.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

namespace endoscan::marker {
namespace {

constexpr double kInitialDamping = 1e-3;
constexpr int kMaxDampingTries = 8;
constexpr double kConvergedStep = 1e-10;

double squared_norm(const cv::Mat& residual) { return residual.dot(residual); }

/// projected - observed as a 2N x 1 column (u0, v0, u1, v1, ...).
cv::Mat residual_of(const std::vector<cv::Point2d>& projected,
                    const std::vector<cv::Point2d>& observed) {
  const int rows = 2 * static_cast<int>(projected.size());
  return cv::Mat(projected, true).reshape(1, rows) - cv::Mat(observed, true).reshape(1, rows);
}

/// Largest per-dot residual (px) and its index in a 2N x 1 residual.
std::pair<double, int> worst_dot(const cv::Mat& residual) {
  std::pair<double, int> worst{0.0, -1};
  for (int i = 0; i < residual.rows / 2; ++i) {
    const double e = std::hypot(residual.at<double>(2 * i), residual.at<double>(2 * i + 1));
    if (e > worst.first) worst = {e, i};
  }
  return worst;
}

}  // namespace

StereoRefiner::StereoRefiner(const Marker& marker, const stereo::StereoCalibration& calibration,
                             const StereoRefinerOptions& options,
                             const DotDetectorOptions& detector)
    : options_(options),
      K_left_(calibration.left.K),
      K_right_(calibration.right.K),
      D_left_(cv::Mat(calibration.left.D, true)),
      D_right_(cv::Mat(calibration.right.D, true)),
      T_right_left_m_(calibration.T_right_left_m),
      detector_(detector) {
  cv::Rodrigues(calibration.R_right_left, rvec_right_left_);
  R_right_left_ = calibration.R_right_left;
  for (const MarkerDot& dot : marker.dots()) {
    model_.emplace_back(dot.x_m, dot.y_m, 0.0);
    diameter_m_.push_back(dot.diameter_m);
  }
}

void StereoRefiner::right_pose(const cv::Vec3d& rvec, const cv::Vec3d& tvec,
                               cv::Vec3d* rvec_right, cv::Vec3d* tvec_right,
                               cv::Mat* d_rvec_right) const {
  cv::Mat dr3dr1, dr3dt1, dr3dr2, dr3dt2, dt3dr1, dt3dt1, dt3dr2, dt3dt2;
  cv::composeRT(rvec, tvec, rvec_right_left_, T_right_left_m_, *rvec_right, *tvec_right, dr3dr1,
                dr3dt1, dr3dr2, dr3dt2, dt3dr1, dt3dt1, dt3dr2, dt3dt2);
  if (d_rvec_right != nullptr) *d_rvec_right = dr3dr1;
}

StereoRefiner::Observations StereoRefiner::find_right_dots(const cv::Mat& right_grey,
                                                           const PoseEstimate& pose) {
  cv::Vec3d rvec_right, tvec_right;
  right_pose(pose.rvec, pose.tvec, &rvec_right, &tvec_right, nullptr);
  std::vector<cv::Point2d> predicted;
  cv::projectPoints(model_, rvec_right, tvec_right, K_right_, D_right_, predicted);
  cv::Matx33d R;
  cv::Rodrigues(rvec_right, R);
  const double focal = std::sqrt(K_right_(0, 0) * K_right_(1, 1));
  Observations right;
  for (std::size_t j = 0; j < model_.size(); ++j) {
    const double z = (R * cv::Vec3d(model_[j].x, model_[j].y, 0.0) + tvec_right)[2];
    DotBlob blob;
    if (z <= 0.0 || !detector_.find_near(right_grey, predicted[j], focal * diameter_m_[j] / z,
                                         options_.max_shift_px, &blob)) {
      continue;
    }
    right.object.push_back(model_[j]);
    right.image.push_back(blob.centre_px);
  }
  return right;
}

StereoRefiner::Step StereoRefiner::linearise(const Observations& left, const Observations& right,
                                             const cv::Vec3d& rvec, const cv::Vec3d& tvec) const {
  std::vector<cv::Point2d> projected;
  cv::Mat jacobian;
  cv::projectPoints(left.object, rvec, tvec, K_left_, D_left_, projected, jacobian);
  Step step{residual_of(projected, left.image), jacobian.colRange(0, 6).clone()};
  cv::Vec3d rvec_right, tvec_right;
  cv::Mat d_rvec_right;
  right_pose(rvec, tvec, &rvec_right, &tvec_right, &d_rvec_right);
  cv::projectPoints(right.object, rvec_right, tvec_right, K_right_, D_right_, projected, jacobian);
  // Chain rule through x_right = R_rl x_left + T_rl: d tvec_right / d tvec = R_rl, and
  // rvec_right depends on rvec alone.
  cv::Mat right_jacobian(jacobian.rows, 6, CV_64F);
  right_jacobian.colRange(0, 3) = jacobian.colRange(0, 3) * d_rvec_right;
  right_jacobian.colRange(3, 6) = jacobian.colRange(3, 6) * cv::Mat(R_right_left_);
  step.jacobian.push_back(right_jacobian);
  step.residual.push_back(residual_of(projected, right.image));
  return step;
}

bool StereoRefiner::optimise(const Observations& left, const Observations& right,
                             cv::Vec3d* rvec, cv::Vec3d* tvec) const {
  double damping = kInitialDamping;
  double cost = squared_norm(linearise(left, right, *rvec, *tvec).residual);
  for (int iteration = 0; iteration < options_.max_iterations; ++iteration) {
    const Step step = linearise(left, right, *rvec, *tvec);
    const cv::Mat A = step.jacobian.t() * step.jacobian;
    const cv::Mat g = step.jacobian.t() * step.residual;
    bool improved = false;
    cv::Mat delta;
    for (int tries = 0; tries < kMaxDampingTries && !improved; ++tries, damping *= 10.0) {
      cv::Mat damped = A.clone();
      damped.diag() += damping * A.diag();
      if (!cv::solve(damped, -g, delta, cv::DECOMP_CHOLESKY)) continue;
      const cv::Vec3d r = *rvec + cv::Vec3d(delta.ptr<double>(0));
      const cv::Vec3d t = *tvec + cv::Vec3d(delta.ptr<double>(3));
      const double trial = squared_norm(linearise(left, right, r, t).residual);
      if (trial < cost) {
        *rvec = r;
        *tvec = t;
        cost = trial;
        improved = true;
      }
    }
    damping = std::max(damping / 100.0, 1e-9);
    if (!improved || cv::norm(delta) < kConvergedStep) break;
  }
  return std::isfinite(cost);
}

int StereoRefiner::refine(const cv::Mat& right_grey, PoseEstimate* pose, std::string* message) {
  Observations left;
  for (std::size_t i = 0; i < pose->model_index.size(); ++i) {
    left.object.push_back(model_[pose->model_index[i]]);
    left.image.emplace_back(pose->pixels[i].x, pose->pixels[i].y);
  }
  Observations right = find_right_dots(right_grey, *pose);
  cv::Vec3d rvec = pose->rvec, tvec = pose->tvec;
  if (!fit_dropping_outlier(left, &right, &rvec, &tvec, message)) return 0;
  const Step step = linearise(left, right, rvec, tvec);
  const double n = static_cast<double>(left.object.size() + right.object.size());
  const double ssr = squared_norm(step.residual);
  const double rms = std::sqrt(ssr / n);
  if (rms > options_.max_rms_px) {
    *message = "stereo: joint RMS " + std::to_string(rms) + " px; mono pose kept";
    return 0;
  }
  const double floor2 = options_.residual_floor_px * options_.residual_floor_px;
  pose->rvec = rvec;
  pose->tvec = tvec;
  pose->T_camera_marker = PoseEstimator::to_isometry(rvec, tvec);
  pose->rms_px = rms;
  pose->covariance = PoseEstimator::ros_covariance(step.jacobian, rvec,
                                                   std::max(ssr / std::max(1.0, 2.0 * n - 6.0), floor2));
  return static_cast<int>(right.object.size());
}

bool StereoRefiner::fit_dropping_outlier(const Observations& left, Observations* right,
                                         cv::Vec3d* rvec, cv::Vec3d* tvec,
                                         std::string* message) const {
  const cv::Vec3d rvec_mono = *rvec, tvec_mono = *tvec;
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (static_cast<int>(right->object.size()) < options_.min_right_dots) {
      *message = "stereo: " + std::to_string(right->object.size()) +
                 " dots found in the right image, need " +
                 std::to_string(options_.min_right_dots) + "; mono pose kept";
      return false;
    }
    *rvec = rvec_mono;
    *tvec = tvec_mono;
    if (!optimise(left, *right, rvec, tvec)) return false;
    const auto [worst_px, worst] = worst_dot(linearise(left, *right, *rvec, *tvec).residual);
    if (worst_px <= options_.max_dot_residual_px) return true;
    // One right dot may be a wrong blob; a left dot off by this much means the views disagree.
    const int right_index = worst - static_cast<int>(left.object.size());
    if (attempt == 1 || right_index < 0) break;
    right->object.erase(right->object.begin() + right_index);
    right->image.erase(right->image.begin() + right_index);
  }
  *message = "stereo: the two views disagree by more than " +
             std::to_string(options_.max_dot_residual_px) + " px; mono pose kept";
  return false;
}

}  // namespace endoscan::marker
