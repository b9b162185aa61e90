#pragma once
/// @file calibration_yaml.hpp
/// The calibration files under config/calib/. Transforms follow ROS/tf: T_a_b maps
/// coordinates in b into a, translation in metres, rotation as a unit quaternion [x, y, z, w].
///
/// Hand-eye file (write_hand_eye_calibration):
///
///     T_ee_marker: {translation_m: [x, y, z], rotation_xyzw: [x, y, z, w]}
///     T_camera_base: {translation_m: [x, y, z], rotation_xyzw: [x, y, z, w]}
///     samples: 12
///     residual_trans_mm_rms: 0.21
///     residual_rot_deg_rms: 0.18
///     method: tsai
///     created: "2026-01-31T12:00:00Z"
///
/// Probe-tip file (write_probe_tip_calibration):
///
///     T_marker_tip: {translation_m: [x, y, z], rotation_xyzw: [x, y, z, w]}
///     samples: 12
///     residual_mm_rms: 0.3
///     method: pivot
///     created: "2026-01-31T12:00:00Z"
///
/// Every key is required and no other key is allowed. Reading rejects, naming the file and
/// the key: a missing or unknown key, a value of the wrong type, a non-finite number, a
/// negative count or residual, and a quaternion whose norm is off 1 by more than 1e-3 (one
/// within that is normalised).

#include "endoscan/core/status.hpp"
#include "endoscan/marker/hand_eye.hpp"

#include <Eigen/Geometry>

#include <string>

namespace endoscan::marker {

/// A hand-eye result as stored: `created` is whatever the caller stamps (ISO 8601 UTC by
/// convention), written and read back verbatim.
struct HandEyeCalibration {
  HandEyeResult result;
  std::string method = "tsai";
  std::string created;
};

/// The probe tip T_M^D as stored, with the pivot calibration's residual and sample count.
struct ProbeTipCalibration {
  Eigen::Isometry3d T_marker_tip = Eigen::Isometry3d::Identity();
  double residual_mm_rms = 0;
  int samples = 0;
  std::string method = "pivot";
  std::string created;
};

/// Writes the file (full double precision, with comments), creating parent folders.
core::Status write_hand_eye_calibration(const std::string& path,
                                        const HandEyeCalibration& calibration);
/// Reads and checks the file; `out` is written only on success.
core::Status read_hand_eye_calibration(const std::string& path, HandEyeCalibration* out);

/// Now as ISO 8601 UTC ("2026-01-31T12:00:00Z"), the calibration files' `created` stamp.
std::string utc_timestamp();

core::Status write_probe_tip_calibration(const std::string& path,
                                         const ProbeTipCalibration& calibration);
core::Status read_probe_tip_calibration(const std::string& path, ProbeTipCalibration* out);

}  // namespace endoscan::marker
