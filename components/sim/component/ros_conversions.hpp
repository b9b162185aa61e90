#pragma once
/// @file ros_conversions.hpp
/// Simulator values as ROS 2 messages.

#include "endoscan/sim/camera_model.hpp"
#include "endoscan/sim/geometry.hpp"
#include "endoscan/sim/psm_sim.hpp"

#include <endoscan/msgs.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace endoscan::sim {

geometry_msgs::msg::Pose to_pose_msg(const Pose& pose);
/// Throws std::invalid_argument when the pose holds NaN or a zero quaternion.
Pose from_pose_msg(const geometry_msgs::msg::Pose& pose);
geometry_msgs::msg::PoseStamped to_pose_stamped(const Pose& pose, std::int64_t stamp_ns,
                                                const std::string& frame_id);
sensor_msgs::msg::JointState to_joint_state(const PsmJointState& joints, std::int64_t stamp_ns);
/// bgr8, mono8 or 32FC1 from the cv::Mat type; throws on any other.
sensor_msgs::msg::Image to_image(const cv::Mat& image, std::int64_t stamp_ns,
                                 const std::string& frame_id);
sensor_msgs::msg::CameraInfo to_camera_info(const CameraInfo& info, std::int64_t stamp_ns,
                                            const std::string& frame_id);
geometry_msgs::msg::TransformStamped to_transform(const Pose& pose, std::int64_t stamp_ns,
                                                  const std::string& parent,
                                                  const std::string& child);

}  // namespace endoscan::sim
