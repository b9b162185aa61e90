#pragma once
/// @file camera_calibration_yaml.hpp
/// Calibration results as files: the YAML of ROS's camera_calibration_parsers (what a ROS
/// camera driver loads from camera_info_url) for one camera, and a stereo file that holds
/// both cameras in that format plus the extrinsics.

#include "endoscan/core/status.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace endoscan::stereo {

/// One camera as sensor_msgs/CameraInfo describes it (ROS conventions): K and D are the raw
/// intrinsics, R the rectifying rotation, P the projection of the rectified camera; for the
/// right camera of a horizontal pair P(0, 3) = Tx = -fx' * baseline_m.
struct CameraCalibration {
  std::string camera_name;
  int width_px = 0;
  int height_px = 0;
  cv::Matx33d K = cv::Matx33d::zeros();
  std::string distortion_model = "plumb_bob";
  std::vector<double> D;  ///< plumb_bob: k1, k2, p1, p2, k3 (OpenCV's distCoeffs order)
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Matx34d P = cv::Matx34d::zeros();
};

/// A calibrated pair. R_right_left and T_right_left_m follow cv::stereoCalibrate:
/// x_right = R_right_left * x_left + T_right_left_m (metres); for a right camera at +x of
/// the left one T_right_left_m is about (-baseline, 0, 0).
struct StereoCalibration {
  CameraCalibration left;
  CameraCalibration right;
  cv::Matx33d R_right_left = cv::Matx33d::eye();
  cv::Vec3d T_right_left_m{0.0, 0.0, 0.0};
  double rms_px = 0.0;  ///< stereo reprojection RMS of the calibration (0 when unknown)
};

/// sensor_msgs/CameraInfo's arrays (row-major), as the simulator's CameraInfo holds them.
struct CameraInfoArrays {
  int width_px = 0;
  int height_px = 0;
  std::string distortion_model = "plumb_bob";
  std::vector<double> d;
  std::array<double, 9> k{};
  std::array<double, 9> r{};
  std::array<double, 12> p{};
};

CameraInfoArrays to_camera_info_arrays(const CameraCalibration& calibration);
CameraCalibration from_camera_info_arrays(const CameraInfoArrays& info,
                                          const std::string& camera_name);

/// Reads a camera_calibration_parsers YAML file (image_width, image_height, camera_name,
/// camera_matrix, distortion_model, distortion_coefficients, rectification_matrix,
/// projection_matrix; matrices as {rows, cols, data}). Errors name the file and the key.
core::Status read_camera_calibration(const std::string& path, CameraCalibration* out);
/// Writes the same format (full double precision, so reading it back gives equal values).
/// Creates the parent folder if needed.
core::Status write_camera_calibration(const std::string& path,
                                      const CameraCalibration& calibration);

/// Reads the stereo file: `left:` and `right:` sections in the camera_calibration format and
/// `stereo:` {rotation: {rows: 3, cols: 3, data}, translation_m: [x, y, z], rms_px}.
core::Status read_stereo_calibration(const std::string& path, StereoCalibration* out);
/// Writes the stereo file and, beside it, <stem>_left.yaml and <stem>_right.yaml: plain
/// camera_calibration files for the two camera drivers' camera_info_url.
core::Status write_stereo_calibration(const std::string& path,
                                      const StereoCalibration& calibration);

/// The paths write_stereo_calibration() writes the per-camera files to.
std::string left_camera_file(const std::string& stereo_path);
std::string right_camera_file(const std::string& stereo_path);

}  // namespace endoscan::stereo
