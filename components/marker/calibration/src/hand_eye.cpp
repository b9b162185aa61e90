#include "endoscan/marker/hand_eye.hpp"

#include "endoscan/marker/pose_errors.hpp"
#include "rotation_checks.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

namespace endoscan::marker {
namespace {

using core::Status;

constexpr std::size_t kMinSamples = 3;
using detail::fixed;

Status check_poses(const std::vector<HandEyeSample>& samples) {
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::string where = "hand-eye: sample " + std::to_string(i) + ": ";
    if (std::string p = detail::rigid_pose_problem(samples[i].T_base_ee); !p.empty()) {
      return Status::error(where + "T_base_ee " + p);
    }
    if (std::string p = detail::rigid_pose_problem(samples[i].T_camera_marker); !p.empty()) {
      return Status::error(where + "T_camera_marker " + p);
    }
  }
  return Status::ok();
}

Status check_rotation_spread(const std::vector<HandEyeSample>& samples,
                             const HandEyeOptions& options) {
  std::vector<Eigen::Matrix3d> rotations;
  rotations.reserve(samples.size());
  for (const HandEyeSample& s : samples) rotations.emplace_back(s.T_base_ee.linear());
  const detail::RotationSpread spread =
      detail::rotation_spread(rotations, options.min_rotation_deg);
  if (spread.max_angle_deg < options.min_rotation_deg) {
    return Status::error(
        "hand-eye: the end effector barely rotates (largest rotation between two samples " +
        fixed(spread.max_angle_deg) + " deg, need " + fixed(options.min_rotation_deg) +
        "); add poses tilted 10-20 deg about two different axes perpendicular to z_E and rolled "
        "about z_E");
  }
  if (spread.axis_spread_deg < options.min_axis_spread_deg) {
    return Status::error("hand-eye: all rotations turn about nearly one axis (axes within " +
                         fixed(spread.axis_spread_deg) + " deg, need " +
                         fixed(options.min_axis_spread_deg) +
                         "); add poses tilted about a second axis perpendicular to the first (e.g. "
                         "about x_E and y_E)");
  }
  return Status::ok();
}

/// Between two samples the end effector and the marker turn by the same angle (the rotations
/// are conjugate through R_E^M), whatever the calibration is.
Status check_rotation_agreement(const std::vector<HandEyeSample>& samples,
                                const HandEyeOptions& options) {
  const Eigen::Matrix3d R_ee_0 = samples[0].T_base_ee.linear();
  const Eigen::Matrix3d R_marker_0 = samples[0].T_camera_marker.linear();
  for (std::size_t i = 1; i < samples.size(); ++i) {
    const double ee_deg =
        detail::rotation_angle_deg(R_ee_0.transpose() * samples[i].T_base_ee.linear());
    const double marker_deg =
        detail::rotation_angle_deg(R_marker_0.transpose() * samples[i].T_camera_marker.linear());
    if (std::abs(ee_deg - marker_deg) > options.max_angle_mismatch_deg) {
      return Status::error("hand-eye: between samples 0 and " + std::to_string(i) +
                           " the end effector turns " + fixed(ee_deg) + " deg but the marker " +
                           fixed(marker_deg) +
                           " deg; a marker pose does not match its robot pose (retake it with the "
                           "arm at rest and the marker tracked)");
    }
  }
  return Status::ok();
}

Status check_samples(const std::vector<HandEyeSample>& samples, const HandEyeOptions& options) {
  if (samples.size() < kMinSamples) {
    return Status::error("hand-eye: need at least 3 samples, got " +
                         std::to_string(samples.size()) +
                         "; record 10-20 poses with varied tilts and rolls");
  }
  if (Status s = check_poses(samples); !s) return s;
  if (Status s = check_rotation_spread(samples, options); !s) return s;
  return check_rotation_agreement(samples, options);
}

void append_cv_pose(const Eigen::Isometry3d& pose, std::vector<cv::Mat>* rotations,
                    std::vector<cv::Mat>* translations) {
  cv::Mat rotation;
  cv::Mat translation;
  cv::eigen2cv(Eigen::Matrix3d(pose.linear()), rotation);
  cv::eigen2cv(Eigen::Vector3d(pose.translation()), translation);
  rotations->push_back(rotation);
  translations->push_back(translation);
}

/// Tsai-Lenz in OpenCV's eye-in-hand form solves X in T_g2b_i * X * T_t2c_i = const. With
/// gripper2base = T_B^E_i and target2cam = T_M^C_i the constant is T_B^C and X = T_E^M
/// (the marker plays the camera, the camera the target).
Status tsai_ee_marker(const std::vector<HandEyeSample>& samples, Eigen::Isometry3d* T_ee_marker) {
  std::vector<cv::Mat> R_base_ee;
  std::vector<cv::Mat> t_base_ee;
  std::vector<cv::Mat> R_marker_camera;
  std::vector<cv::Mat> t_marker_camera;
  for (const HandEyeSample& s : samples) {
    append_cv_pose(s.T_base_ee, &R_base_ee, &t_base_ee);
    append_cv_pose(s.T_camera_marker.inverse(), &R_marker_camera, &t_marker_camera);
  }
  cv::Mat R_x;
  cv::Mat t_x;
  try {
    cv::calibrateHandEye(R_base_ee, t_base_ee, R_marker_camera, t_marker_camera, R_x, t_x,
                         cv::CALIB_HAND_EYE_TSAI);
  } catch (const cv::Exception& error) {
    return Status::error(std::string("hand-eye: OpenCV Tsai-Lenz failed: ") + error.what());
  }
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  cv::cv2eigen(R_x, rotation);
  cv::cv2eigen(t_x, translation);
  if (!rotation.allFinite() || !translation.allFinite()) {
    return Status::error(
        "hand-eye: Tsai-Lenz gave a non-finite result; the poses are degenerate, add tilts about "
        "two different axes");
  }
  T_ee_marker->linear() = detail::nearest_rotation(rotation);
  T_ee_marker->translation() = translation;
  return Status::ok();
}

/// T_C^B = T_C^M_i * (T_E^M)^-1 * (T_B^E_i)^-1 per sample; rotations averaged by the chordal
/// mean (SVD projection of their sum), translations by the arithmetic mean.
Eigen::Isometry3d mean_camera_base(const std::vector<HandEyeSample>& samples,
                                   const Eigen::Isometry3d& T_ee_marker) {
  Eigen::Matrix3d rotation_sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d translation_sum = Eigen::Vector3d::Zero();
  for (const HandEyeSample& s : samples) {
    const Eigen::Isometry3d T_camera_base =
        s.T_camera_marker * T_ee_marker.inverse() * s.T_base_ee.inverse();
    rotation_sum += T_camera_base.linear();
    translation_sum += T_camera_base.translation();
  }
  Eigen::Isometry3d mean = Eigen::Isometry3d::Identity();
  mean.linear() = detail::nearest_rotation(rotation_sum);
  mean.translation() = translation_sum / static_cast<double>(samples.size());
  return mean;
}

void fill_residuals(const std::vector<HandEyeSample>& samples, HandEyeResult* result) {
  double trans_sq_sum = 0.0;
  double rot_sq_sum = 0.0;
  for (const HandEyeSample& s : samples) {
    const Eigen::Isometry3d predicted = predict_camera_marker(*result, s.T_base_ee);
    trans_sq_sum += std::pow(translation_error_mm(predicted, s.T_camera_marker), 2);
    rot_sq_sum += std::pow(rotation_error_deg(predicted, s.T_camera_marker), 2);
  }
  const auto n = static_cast<double>(samples.size());
  result->samples = static_cast<int>(samples.size());
  result->residual_trans_mm_rms = std::sqrt(trans_sq_sum / n);
  result->residual_rot_deg_rms = std::sqrt(rot_sq_sum / n);
}

/// T_E^M solved with the marker frame re-expressed as M' = M * Q (T_M^M' = Q), then Q taken
/// back out: X = X' * Q^-1.
Status tsai_reframed(const std::vector<HandEyeSample>& samples, const Eigen::Matrix3d& Q,
                     HandEyeResult* result) {
  Eigen::Isometry3d T_marker_reframed = Eigen::Isometry3d::Identity();
  T_marker_reframed.linear() = Q;
  std::vector<HandEyeSample> reframed = samples;
  for (HandEyeSample& s : reframed) s.T_camera_marker = s.T_camera_marker * T_marker_reframed;
  Eigen::Isometry3d T_ee_reframed = Eigen::Isometry3d::Identity();
  if (Status s = tsai_ee_marker(reframed, &T_ee_reframed); !s) return s;
  result->T_ee_marker = T_ee_reframed * T_marker_reframed.inverse();
  result->T_camera_base = mean_camera_base(samples, result->T_ee_marker);
  fill_residuals(samples, result);
  return Status::ok();
}

/// Tsai-Lenz parametrises the unknown rotation by a Rodrigues vector scaled by 1/cos(angle/2),
/// which is singular at 180 degrees: a marker turned half a turn from the end effector (as on
/// the sim's adapter, x_M = -x_D, y_M = -z_D) comes out wrong. Whatever R_E^M is, one of four
/// re-framings of M by quarter turns keeps the solved rotation away from 180 degrees; the one
/// that explains the samples best wins.
Status tsai_best_framing(const std::vector<HandEyeSample>& samples, HandEyeResult* best) {
  const double quarter = M_PI / 2.0;
  const Eigen::Matrix3d framings[] = {
      Eigen::Matrix3d::Identity(),
      Eigen::AngleAxisd(quarter, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::AngleAxisd(quarter, Eigen::Vector3d::UnitY()).toRotationMatrix(),
      Eigen::AngleAxisd(quarter, Eigen::Vector3d::UnitZ()).toRotationMatrix()};
  Status last = Status::error("hand-eye: no framing solved");
  double best_score = std::numeric_limits<double>::infinity();
  for (const Eigen::Matrix3d& Q : framings) {
    HandEyeResult candidate;
    last = tsai_reframed(samples, Q, &candidate);
    if (!last) continue;
    // 1 mm of residual weighs as much as 1 degree.
    const double score = candidate.residual_trans_mm_rms + candidate.residual_rot_deg_rms;
    if (score < best_score) {
      best_score = score;
      *best = candidate;
    }
  }
  return std::isfinite(best_score) ? Status::ok() : last;
}

}  // namespace

Status solve_hand_eye(const std::vector<HandEyeSample>& samples, HandEyeResult* out,
                      const HandEyeOptions& options) {
  if (out == nullptr) return Status::error("hand-eye: no output given (out is null)");
  if (Status s = check_samples(samples, options); !s) return s;
  HandEyeResult result;
  if (Status s = tsai_best_framing(samples, &result); !s) return s;
  *out = result;
  return Status::ok();
}

Eigen::Isometry3d predict_camera_marker(const HandEyeResult& calibration,
                                        const Eigen::Isometry3d& T_base_ee) {
  return calibration.T_camera_base * T_base_ee * calibration.T_ee_marker;
}

}  // namespace endoscan::marker
