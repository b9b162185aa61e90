#include "ros_conversions.hpp"

#include "endoscan/core/node.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace endoscan::sim {

geometry_msgs::msg::Pose to_pose_msg(const Pose& pose) {
  geometry_msgs::msg::Pose msg;
  const Eigen::Quaterniond q(pose.linear());
  msg.position().x(pose.translation().x());
  msg.position().y(pose.translation().y());
  msg.position().z(pose.translation().z());
  msg.orientation().x(q.x());
  msg.orientation().y(q.y());
  msg.orientation().z(q.z());
  msg.orientation().w(q.w());
  return msg;
}

Pose from_pose_msg(const geometry_msgs::msg::Pose& msg) {
  const auto& o = msg.orientation();
  Eigen::Quaterniond q(o.w(), o.x(), o.y(), o.z());
  if (!std::isfinite(q.norm()) || q.norm() < 1e-9) {
    throw std::invalid_argument("orientation is not a usable quaternion");
  }
  Pose pose = Pose::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = Vec3(msg.position().x(), msg.position().y(), msg.position().z());
  if (!pose.translation().allFinite()) throw std::invalid_argument("position is not finite");
  return pose;
}

geometry_msgs::msg::PoseStamped to_pose_stamped(const Pose& pose, std::int64_t stamp_ns,
                                                const std::string& frame_id) {
  geometry_msgs::msg::PoseStamped msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id);
  msg.pose(to_pose_msg(pose));
  return msg;
}

sensor_msgs::msg::JointState to_joint_state(const PsmJointState& joints, std::int64_t stamp_ns) {
  sensor_msgs::msg::JointState msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.name(joints.name);
  msg.position(std::vector<double>(joints.position.data(),
                                   joints.position.data() + joints.position.size()));
  msg.velocity(std::vector<double>(joints.velocity.data(),
                                   joints.velocity.data() + joints.velocity.size()));
  return msg;
}

sensor_msgs::msg::Image to_image(const cv::Mat& image, std::int64_t stamp_ns,
                                 const std::string& frame_id) {
  sensor_msgs::msg::Image msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id);
  switch (image.type()) {
    case CV_8UC3: msg.encoding("bgr8"); break;
    case CV_8UC1: msg.encoding("mono8"); break;
    case CV_32FC1: msg.encoding("32FC1"); break;
    default: throw std::invalid_argument("to_image: unsupported cv::Mat type");
  }
  const cv::Mat packed = image.isContinuous() ? image : image.clone();
  msg.height(static_cast<std::uint32_t>(packed.rows));
  msg.width(static_cast<std::uint32_t>(packed.cols));
  msg.step(static_cast<std::uint32_t>(packed.cols * packed.elemSize()));
  msg.data().assign(packed.data, packed.data + packed.total() * packed.elemSize());
  return msg;
}

sensor_msgs::msg::CameraInfo to_camera_info(const CameraInfo& info, std::int64_t stamp_ns,
                                            const std::string& frame_id) {
  sensor_msgs::msg::CameraInfo msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id);
  msg.height(info.height);
  msg.width(info.width);
  msg.distortion_model(info.distortion_model);
  msg.d(info.d);
  msg.k(info.k);
  msg.r(info.r);
  msg.p(info.p);
  msg.binning_x(info.binning_x);
  msg.binning_y(info.binning_y);
  msg.roi().x_offset(info.roi_x_offset);
  msg.roi().y_offset(info.roi_y_offset);
  msg.roi().height(info.roi_height);
  msg.roi().width(info.roi_width);
  msg.roi().do_rectify(info.roi_do_rectify);
  return msg;
}

geometry_msgs::msg::TransformStamped to_transform(const Pose& pose, std::int64_t stamp_ns,
                                                  const std::string& parent,
                                                  const std::string& child) {
  geometry_msgs::msg::TransformStamped msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(parent);
  msg.child_frame_id(child);
  const auto pose_msg = to_pose_msg(pose);
  msg.transform().translation().x(pose_msg.position().x());
  msg.transform().translation().y(pose_msg.position().y());
  msg.transform().translation().z(pose_msg.position().z());
  msg.transform().rotation(pose_msg.orientation());
  return msg;
}

}  // namespace endoscan::sim
