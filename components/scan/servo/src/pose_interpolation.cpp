#include "endoscan/scan/pose_interpolation.hpp"

namespace endoscan::scan {

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to,
                                   double s) {
  // The end points exactly, so that a follower ends on the planned waypoint and not on the
  // slerp's rounding of it.
  if (s == 0.0) return from;
  if (s == 1.0) return to;
  const Eigen::Quaterniond q_from(from.linear());
  const Eigen::Quaterniond q_to(to.linear());
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  // Eigen's slerp takes the shorter arc (it flips q_to when the dot product is negative).
  pose.linear() = q_from.slerp(s, q_to).normalized().toRotationMatrix();
  pose.translation() = (1.0 - s) * from.translation() + s * to.translation();
  return pose;
}

Eigen::Isometry3d scale_pose(const Eigen::Isometry3d& delta, double s) {
  return interpolate_pose(Eigen::Isometry3d::Identity(), delta, s);
}

}  // namespace endoscan::scan
