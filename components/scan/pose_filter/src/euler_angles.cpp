#include "endoscan/scan/euler_angles.hpp"

#include <algorithm>
#include <cmath>

namespace endoscan::scan {
namespace {

constexpr double kPi = 3.14159265358979323846;  // EIGEN_PI is a long double

}  // namespace

double wrap_angle(double angle_rad) {
  // remainder() maps to [-pi, pi] exactly, whatever the number of turns.
  return std::remainder(angle_rad, 2.0 * kPi);
}

Eigen::Vector3d wrap_angles(const Eigen::Vector3d& angles_rad) {
  return {wrap_angle(angles_rad.x()), wrap_angle(angles_rad.y()), wrap_angle(angles_rad.z())};
}

Eigen::Vector3d rpy_from_quaternion(const Eigen::Quaterniond& q, const Eigen::Vector3d& near_rpy) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const Eigen::Vector3d first(std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0)));
  // The same rotation: roll + pi, pi - pitch, yaw + pi.
  const Eigen::Vector3d second =
      wrap_angles(Eigen::Vector3d(first.x() + kPi, kPi - pitch, first.z() + kPi));
  const double d_first = wrap_angles(first - near_rpy).squaredNorm();
  const double d_second = wrap_angles(second - near_rpy).squaredNorm();
  return d_second < d_first ? second : first;
}

Eigen::Quaterniond quaternion_from_rpy(const Eigen::Vector3d& rpy_rad) {
  return Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX());
}

}  // namespace endoscan::scan
