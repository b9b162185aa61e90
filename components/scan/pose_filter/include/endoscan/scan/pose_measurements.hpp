#pragma once
/// @file pose_measurements.hpp
/// What the pose filter takes in (camera pose, pCLE mosaic position) and gives out (the pose
/// estimate with covariance), in SI units except fields whose names end in a unit.

#include <Eigen/Geometry>

#include <cstdint>
#include <string>

namespace endoscan::scan {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// T_C^D from the marker tracker (/probe/camera_pose or /probe/camera_pose_with_covariance).
struct CameraPoseMeasurement {
  std::int64_t stamp_ns = 0;  ///< capture time of the image, not the arrival time
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< normalised on use
  /// Used instead of the options' sd when set: ROS PoseWithCovariance order and convention
  /// (x, y, z, then rotations about the fixed X, Y, Z axes, i.e. roll, pitch, yaw).
  bool has_covariance = false;
  Matrix6d covariance = Matrix6d::Zero();
};

/// The cumulative position of the current pCLE frame in the region's mosaic (MosaicShift's
/// x_um, y_um), i.e. the probe tip's in-plane position along T_C^I's x and y axes.
struct PcleShiftMeasurement {
  std::int64_t stamp_ns = 0;  ///< the pCLE frame's stamp
  std::string region_id;      ///< must have been given to KalmanPoseFilter::set_region()
  double x_um = 0.0;
  double y_um = 0.0;
  bool valid = true;  ///< MosaicShift.valid; invalid shifts are ignored (counted)
};

/// The filtered pose of the probe tip in the camera frame at one instant.
struct PoseEstimate {
  std::int64_t stamp_ns = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< T_C^D
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();  ///< the state's roll, pitch, yaw
  Eigen::Vector3d rpy_rate_radps = Eigen::Vector3d::Zero();
  /// Position (m) and orientation (rad) covariance, ROS PoseWithCovariance order: x, y, z,
  /// then roll, pitch, yaw (rotations about the fixed X, Y, Z axes) - the state's own angles.
  Matrix6d covariance = Matrix6d::Zero();
  Eigen::Vector2d pcle_offset_m = Eigen::Vector2d::Zero();  ///< estimated mosaic offset
};

/// What happened to the measurements given so far (each measurement counted once).
struct PoseFilterCounters {
  std::uint64_t camera_accepted = 0;
  std::uint64_t pcle_accepted = 0;
  std::uint64_t late_replayed = 0;       ///< accepted out of stamp order, filter re-run
  std::uint64_t rejected_too_old = 0;    ///< older than the history window
  std::uint64_t rejected_invalid = 0;    ///< NaN, infinite, bad quaternion or covariance
  std::uint64_t rejected_unknown_region = 0;
  std::uint64_t pcle_flagged_invalid = 0;  ///< valid == false, ignored
};

}  // namespace endoscan::scan
