#include "endoscan/geometry/pose_msgs.hpp"

#include "endoscan/core/node.hpp"

#include <cmath>

namespace endoscan::geometry {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

bool all_finite(const geometry_msgs::msg::Pose& msg) {
  const auto& p = msg.position();
  const auto& q = msg.orientation();
  for (double v : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()}) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

geometry_msgs::msg::Pose to_pose_msg(const Eigen::Isometry3d& pose) {
  geometry_msgs::msg::Pose msg;
  msg.position().x(pose.translation().x());
  msg.position().y(pose.translation().y());
  msg.position().z(pose.translation().z());
  const Eigen::Quaterniond q(pose.linear());
  msg.orientation().x(q.x());
  msg.orientation().y(q.y());
  msg.orientation().z(q.z());
  msg.orientation().w(q.w());
  return msg;
}

geometry_msgs::msg::PoseStamped to_pose_stamped(const Eigen::Isometry3d& pose, std::int64_t stamp_ns,
                                                const std::string& frame_id) {
  geometry_msgs::msg::PoseStamped msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id);
  msg.pose(to_pose_msg(pose));
  return msg;
}

geometry_msgs::msg::PoseWithCovarianceStamped to_pose_with_covariance_stamped(
    const Eigen::Isometry3d& pose, const Covariance6d& covariance, std::int64_t stamp_ns,
    const std::string& frame_id) {
  geometry_msgs::msg::PoseWithCovarianceStamped msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id);
  msg.pose().pose(to_pose_msg(pose));
  std::array<double, 36> values{};
  for (std::size_t r = 0; r < 6; ++r) {
    for (std::size_t c = 0; c < 6; ++c) {
      values[6 * r + c] = covariance(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    }
  }
  msg.pose().covariance(values);
  return msg;
}

core::Status from_pose_msg(const geometry_msgs::msg::Pose& msg, Eigen::Isometry3d* out,
                           double quaternion_tolerance) {
  if (!all_finite(msg)) return core::Status::error("pose holds NaN or infinity");
  const auto& o = msg.orientation();
  Eigen::Quaterniond q(o.w(), o.x(), o.y(), o.z());
  if (std::abs(q.norm() - 1.0) > quaternion_tolerance) {
    return core::Status::error("quaternion norm " + std::to_string(q.norm()) + " is not 1");
  }
  q.normalize();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = Eigen::Vector3d(msg.position().x(), msg.position().y(), msg.position().z());
  *out = pose;
  return core::Status::ok();
}

core::Status from_path_msg(const nav_msgs::msg::Path& msg, std::vector<Eigen::Isometry3d>* poses,
                           std::vector<std::int64_t>* stamps_ns) {
  poses->clear();
  if (stamps_ns != nullptr) stamps_ns->clear();
  for (const auto& stamped : msg.poses()) {
    Eigen::Isometry3d pose;
    if (core::Status s = from_pose_msg(stamped.pose(), &pose); !s) {
      const std::string index = std::to_string(poses->size());
      poses->clear();
      if (stamps_ns != nullptr) stamps_ns->clear();
      return core::Status::error("pose " + index + ": " + s.message());
    }
    poses->push_back(pose);
    if (stamps_ns != nullptr) stamps_ns->push_back(core::from_time_msg(stamped.header().stamp()));
  }
  return core::Status::ok();
}

core::Status pose_from_xyz_quaternion(const std::vector<double>& values, Eigen::Isometry3d* out) {
  if (values.size() != 7) {
    return core::Status::error("expected 7 numbers [x, y, z, qx, qy, qz, qw] (metres, unit quaternion), got " +
                               std::to_string(values.size()));
  }
  geometry_msgs::msg::Pose msg;
  msg.position().x(values[0]);
  msg.position().y(values[1]);
  msg.position().z(values[2]);
  msg.orientation().x(values[3]);
  msg.orientation().y(values[4]);
  msg.orientation().z(values[5]);
  msg.orientation().w(values[6]);
  return from_pose_msg(msg, out);
}

Covariance6d compose_covariance(const Eigen::Isometry3d& T, const Covariance6d& covariance_T,
                                const Eigen::Isometry3d& X) {
  // t' = R t_X + t: a rotation error dtheta moves t' by dtheta x (R t_X); the rotation error
  // itself is unchanged because X multiplies on the right.
  Covariance6d J = Covariance6d::Identity();
  J.block<3, 3>(0, 3) = -skew(T.linear() * X.translation());
  return J * covariance_T * J.transpose();
}

}  // namespace endoscan::geometry
