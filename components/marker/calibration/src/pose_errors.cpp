#include "endoscan/marker/pose_errors.hpp"

#include <cmath>
#include <cstddef>
#include <limits>

namespace endoscan::marker {
namespace {

constexpr double kRadToDeg = 180.0 / EIGEN_PI;

/// Mean of |e|, population standard deviation and RMS of a list of non-negative errors.
struct Moments {
  double mae = 0.0;
  double std = 0.0;
  double rmse = 0.0;
};

Moments moments(const std::vector<double>& errors) {
  const auto n = static_cast<double>(errors.size());
  double sum = 0.0;
  double sq_sum = 0.0;
  for (const double e : errors) {
    sum += e;
    sq_sum += e * e;
  }
  Moments m;
  m.mae = sum / n;
  m.rmse = std::sqrt(sq_sum / n);
  double deviation_sq_sum = 0.0;
  for (const double e : errors) deviation_sq_sum += (e - m.mae) * (e - m.mae);
  m.std = std::sqrt(deviation_sq_sum / n);
  return m;
}

PoseErrorStats undefined_stats() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return PoseErrorStats{nan, nan, nan, nan, nan, nan, 0};
}

}  // namespace

PoseErrorStats pose_error_stats(const std::vector<Eigen::Isometry3d>& estimated,
                                const std::vector<Eigen::Isometry3d>& truth) {
  if (estimated.empty() || estimated.size() != truth.size()) return undefined_stats();
  std::vector<double> trans_mm;
  std::vector<double> rot_deg;
  trans_mm.reserve(estimated.size());
  rot_deg.reserve(estimated.size());
  for (std::size_t i = 0; i < estimated.size(); ++i) {
    trans_mm.push_back(translation_error_mm(estimated[i], truth[i]));
    rot_deg.push_back(rotation_error_deg(estimated[i], truth[i]));
  }
  const Moments t = moments(trans_mm);
  const Moments r = moments(rot_deg);
  return PoseErrorStats{
      t.mae, t.std, t.rmse, r.mae, r.std, r.rmse, static_cast<int>(estimated.size())};
}

double translation_error_mm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return 1000.0 * (a.translation() - b.translation()).norm();
}

double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  // atan2 of the quaternion keeps small angles accurate, where acos((trace - 1) / 2) does not.
  const Eigen::Quaterniond q(Eigen::Matrix3d(a.linear().transpose() * b.linear()));
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * kRadToDeg;
}

}  // namespace endoscan::marker
