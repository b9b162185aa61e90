#pragma once
/// @file scan_report.hpp
/// What `endoscan scan --out DIR` writes about one region: the planned and the true
/// trajectories (CSV and a PNG plot on the scan's tangent plane) and an accuracy summary.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/timed_path.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace endoscan::cli {

/// A stamped tip pose T_C^D (camera frame).
struct StampedTip {
  std::int64_t stamp_ns = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

/// One /mosaic/shift as recorded (micrometres in the region's mosaic frame).
struct ShiftSample {
  std::int64_t stamp_ns = 0;  ///< the pCLE frame's
  double dx_um = 0.0;
  double dy_um = 0.0;
  double x_um = 0.0;
  double y_um = 0.0;
  bool valid = false;
  double ncc = 0.0;  ///< 0 for a valid frame placed at the camera's estimate (nothing registered)
};

/// Everything recorded during one region's scan.
struct ScanRecord {
  std::string region_id;
  std::vector<Eigen::Isometry3d> planned_global;  ///< /scan/global_trajectory
  std::vector<Eigen::Isometry3d> planned_local;   ///< /scan/trajectory
  scan::TimedPath local_path;                     ///< the timed local pattern of /servo/path
  std::vector<StampedTip> filtered;               ///< /probe/pose
  std::vector<StampedTip> camera;                 ///< /probe/camera_pose
  std::vector<StampedTip> truth;                  ///< /sim/truth/probe_tip (simulation only)
  std::vector<ShiftSample> shifts;                ///< /mosaic/shift of this region
  double coverage_fraction = 0.0;
  std::string final_state;
  std::string final_message;
  double duration_s = 0.0;
};

/// Errors of the true tip against where it should have been while the local pattern ran.
struct ScanAccuracy {
  int samples = 0;
  double in_plane_mm_mean = 0.0;  ///< on the start pose's tangent plane
  double in_plane_mm_std = 0.0;
  double in_plane_mm_max = 0.0;
  double normal_mm_mean = 0.0;    ///< along the probe axis (the depth servo's offset included)
  double rot_deg_mean = 0.0;
  double rot_deg_std = 0.0;
  double filter_mm_mean = 0.0;    ///< /probe/pose against the truth, translation
};

/// Compares the truth with the timed local path (the desired pose at each truth stamp).
ScanAccuracy compute_scan_accuracy(const ScanRecord& record);

/// Writes <dir>/<region>_planned.csv, <region>_tip.csv, <region>_trajectory.png and
/// <region>_accuracy.yaml; creates dir. Fails naming the file it could not write.
core::Status write_scan_report(const ScanRecord& record, const std::string& dir);

}  // namespace endoscan::cli
