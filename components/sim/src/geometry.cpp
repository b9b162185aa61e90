#include "endoscan/sim/geometry.hpp"

namespace endoscan::sim {

Eigen::Matrix3d rotation_aiming_z(const Vec3& direction, double roll_rad) {
  const Vec3 z = direction.normalized();
  // Any axis not parallel to z seeds the frame; x is then made orthogonal to z.
  const Vec3 seed = std::abs(z.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 x = (seed - seed.dot(z) * z).normalized();
  const Vec3 y = z.cross(x);
  Eigen::Matrix3d rotation;
  rotation.col(0) = x;
  rotation.col(1) = y;
  rotation.col(2) = z;
  return rotation * Eigen::AngleAxisd(roll_rad, Vec3::UnitZ()).toRotationMatrix();
}

}  // namespace endoscan::sim
