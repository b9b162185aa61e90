#include "endoscan/marker/pivot.hpp"

#include "rotation_checks.hpp"

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

namespace endoscan::marker {
namespace {

using core::Status;
using detail::fixed;

constexpr std::size_t kMinPoses = 4;

Status check_poses(const std::vector<Eigen::Isometry3d>& poses) {
  if (poses.size() < kMinPoses) {
    return Status::error("pivot: need at least 4 poses, got " + std::to_string(poses.size()) +
                         "; record 10-20 poses turning the instrument about its tip");
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (std::string p = detail::rigid_pose_problem(poses[i]); !p.empty()) {
      return Status::error("pivot: pose " + std::to_string(i) + ": T_camera_marker " + p);
    }
  }
  return Status::ok();
}

Status check_spread(const std::vector<Eigen::Isometry3d>& poses, const PivotOptions& options) {
  std::vector<Eigen::Matrix3d> rotations;
  rotations.reserve(poses.size());
  for (const Eigen::Isometry3d& pose : poses) rotations.emplace_back(pose.linear());
  const detail::RotationSpread spread = detail::rotation_spread(rotations, options.min_spread_deg);
  if (spread.max_angle_deg < options.min_spread_deg) {
    return Status::error("pivot: ill-conditioned, the marker turns only " +
                         fixed(spread.max_angle_deg) + " deg between poses (need " +
                         fixed(options.min_spread_deg) +
                         "); tilt the instrument further about its tip, 15-25 deg each way");
  }
  if (spread.axis_spread_deg < options.min_axis_spread_deg) {
    return Status::error(
        "pivot: ill-conditioned, all rotations turn about nearly one axis (axes within " +
        fixed(spread.axis_spread_deg) +
        " deg); the tip's position along that axis is undetermined, tilt about a second axis too");
  }
  return Status::ok();
}

/// Rows 3i..3i+2 of [R_i  -I][p_M; p_C] = -t_i.
void build_system(const std::vector<Eigen::Isometry3d>& poses, Eigen::MatrixXd* A,
                  Eigen::VectorXd* b) {
  const auto rows = static_cast<Eigen::Index>(3 * poses.size());
  A->resize(rows, 6);
  b->resize(rows);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(3 * i);
    A->block<3, 3>(row, 0) = poses[i].linear();
    A->block<3, 3>(row, 3) = -Eigen::Matrix3d::Identity();
    b->segment<3>(row) = -poses[i].translation();
  }
}

void fill_residuals(const std::vector<Eigen::Isometry3d>& poses, PivotResult* result) {
  double sq_sum_mm2 = 0.0;
  double max_mm = 0.0;
  for (const Eigen::Isometry3d& pose : poses) {
    const double mm = 1000.0 * (pose * result->tip_in_marker_m - result->pivot_in_camera_m).norm();
    sq_sum_mm2 += mm * mm;
    max_mm = std::max(max_mm, mm);
  }
  result->residual_mm_rms = std::sqrt(sq_sum_mm2 / static_cast<double>(poses.size()));
  result->residual_mm_max = max_mm;
  result->samples = static_cast<int>(poses.size());
}

}  // namespace

Status solve_pivot(const std::vector<Eigen::Isometry3d>& T_camera_marker, PivotResult* out,
                   const PivotOptions& options) {
  if (out == nullptr) return Status::error("pivot: no output given (out is null)");
  if (Status s = check_poses(T_camera_marker); !s) return s;
  if (Status s = check_spread(T_camera_marker, options); !s) return s;
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  build_system(T_camera_marker, &A, &b);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < 6) {
    return Status::error("pivot: the system is rank-deficient (rank " + std::to_string(qr.rank()) +
                         " of 6); tilt about two different axes");
  }
  const Eigen::VectorXd x = qr.solve(b);
  PivotResult result;
  result.tip_in_marker_m = x.head<3>();
  result.pivot_in_camera_m = x.tail<3>();
  fill_residuals(T_camera_marker, &result);
  *out = result;
  return Status::ok();
}

Eigen::Isometry3d probe_tip_transform(const HandEyeResult& hand_eye,
                                      const Eigen::Matrix3d& R_ee_tip, const PivotResult& pivot) {
  Eigen::Isometry3d T_marker_tip = Eigen::Isometry3d::Identity();
  T_marker_tip.linear() = hand_eye.T_ee_marker.linear().transpose() * R_ee_tip;
  T_marker_tip.translation() = pivot.tip_in_marker_m;
  return T_marker_tip;
}

Eigen::Matrix3d adapter_rotation_marker_tip(double face_tilt_rad) {
  Eigen::Matrix3d R_tip_marker;  // columns: x_M, y_M, z_M in D before the tilt
  R_tip_marker.col(0) = -Eigen::Vector3d::UnitX();
  R_tip_marker.col(1) = -Eigen::Vector3d::UnitZ();
  R_tip_marker.col(2) = -Eigen::Vector3d::UnitY();
  R_tip_marker = R_tip_marker * Eigen::AngleAxisd(-face_tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return R_tip_marker.transpose();
}

Eigen::Isometry3d probe_tip_transform(const Eigen::Matrix3d& R_marker_tip, const PivotResult& pivot) {
  Eigen::Isometry3d T_marker_tip = Eigen::Isometry3d::Identity();
  T_marker_tip.linear() = R_marker_tip;
  T_marker_tip.translation() = pivot.tip_in_marker_m;
  return T_marker_tip;
}

}  // namespace endoscan::marker
