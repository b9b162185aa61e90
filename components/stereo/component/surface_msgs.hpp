#pragma once
/// @file surface_msgs.hpp
/// The surface and the cameras as ROS messages: SurfaceCloud <-> sensor_msgs/PointCloud2,
/// sensor_msgs/CameraInfo -> CameraCalibration.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"
#include "endoscan/stereo/surface_cloud.hpp"

#include <endoscan/msgs.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace endoscan::stereo {

/// An unorganised, dense, little-endian PointCloud2 of `points` points whose fields are the
/// float32 `field_names` in that order (4 bytes each), stamped, its data sized and zeroed:
/// the layout every cloud we publish has; the caller fills data().
sensor_msgs::msg::PointCloud2 float_cloud_msg(const std::vector<std::string>& field_names, std::size_t points,
                                              std::int64_t stamp_ns, const std::string& frame_id);

/// PointCloud2 with float32 fields x, y, z, normal_x, normal_y, normal_z and rgb (the colour
/// packed as 0x00RRGGBB into the float's bits, PCL's and RViz's convention), 28 bytes a
/// point, little-endian, unorganised (height 1), dense (no NaN points).
sensor_msgs::msg::PointCloud2 to_point_cloud2(const SurfaceCloud& cloud, std::int64_t stamp_ns,
                                              const std::string& frame_id);

/// Reads any PointCloud2 that has float32 x, y, z (normals and rgb when present, else 0):
/// so downstream components take clouds from other ROS tools too. Fails on a missing or
/// non-float32 x/y/z field or a data size that does not match.
core::Status from_point_cloud2(const sensor_msgs::msg::PointCloud2& msg, SurfaceCloud* cloud);

/// camera_info for one camera (K, D, R, P, size as the arrays hold them).
sensor_msgs::msg::CameraInfo to_camera_info_msg(const CameraInfoArrays& info, std::int64_t stamp_ns,
                                                const std::string& frame_id);

/// The calibration a camera_info message carries (K, D, R, P, size).
CameraCalibration from_camera_info_msg(const sensor_msgs::msg::CameraInfo& msg,
                                       const std::string& camera_name);

}  // namespace endoscan::stereo
