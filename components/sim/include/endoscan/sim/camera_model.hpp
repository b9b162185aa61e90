#pragma once
/// @file camera_model.hpp
/// The simulated stereo laparoscope's optics: pinhole + plumb_bob distortion per camera, the
/// stereo pair's geometry, and the sensor_msgs/CameraInfo each camera publishes.
///
/// Pixel convention (OpenCV's and ROS's): integer pixel coordinates are pixel centres, (0, 0) is
/// the centre of the top-left pixel, u grows right and v down.

#include "endoscan/sim/geometry.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::sim {

/// Intrinsics of one camera of the pair. Defaults: the left camera of a PAL (720x576) stereo
/// laparoscope such as the da Vinci SD scope, about 47 degrees horizontal field of view, mild
/// barrel distortion. PAL pixels are not quite square, hence fx != fy.
struct CameraModelConfig {
  int width_px = 720;
  int height_px = 576;
  double fx_px = 835.2;  ///< focal length in pixels along u
  double fy_px = 838.6;  ///< focal length in pixels along v
  double cx_px = 364.8;  ///< principal point (a few pixels off centre, as on a real sensor)
  double cy_px = 285.3;
  double k1 = -0.105;    ///< plumb_bob radial terms (barrel: k1 < 0)
  double k2 = 0.062;
  double p1 = 0.0008;    ///< plumb_bob tangential terms (slight lens decentring)
  double p2 = -0.0005;
  double k3 = 0.0;
};

/// One pinhole camera with plumb_bob (Brown-Conrady) distortion, exactly OpenCV's model:
/// project() matches cv::projectPoints and back_project() inverts it to better than 1e-9 px.
/// The constructor rejects intrinsics that are not finite or positive and distortion that
/// folds the image over (the distortion must stay monotonic out to the image corners, or
/// undistortion would be ambiguous). Immutable and cheap to copy.
class CameraModel {
 public:
  explicit CameraModel(const CameraModelConfig& config = {});

  /// Pixel (u, v) of a point in this camera's optical frame; nullopt behind the camera (z <= 0).
  /// The pixel may lie outside the image: check with in_image().
  std::optional<Eigen::Vector2d> project(const Vec3& point_camera) const;
  /// Unit ray in this camera's frame through pixel (u, v) (inverse of project()).
  Vec3 back_project(const Eigen::Vector2d& pixel) const;

  /// Ideal normalised coordinates (x/z, y/z) -> distorted normalised coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  /// Inverse of distort() by Newton's method (converges in a few steps for laparoscope lenses).
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const;

  bool in_image(const Eigen::Vector2d& pixel) const;
  Eigen::Matrix3d K() const;
  /// (k1, k2, p1, p2, k3), the order of ROS's D and OpenCV's distCoeffs.
  std::array<double, 5> distortion() const;
  int width_px() const { return config_.width_px; }
  int height_px() const { return config_.height_px; }
  const CameraModelConfig& config() const { return config_; }

 private:
  Eigen::Matrix2d distortion_jacobian(const Eigen::Vector2d& normalised) const;

  CameraModelConfig config_;
};

/// sensor_msgs/CameraInfo without the header (the publisher stamps it and sets frame_id),
/// field for field, in ROS's row-major order.
struct CameraInfo {
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::string distortion_model = "plumb_bob";
  std::vector<double> d;     ///< k1, k2, p1, p2, k3
  std::array<double, 9> k{};   ///< raw intrinsics
  std::array<double, 9> r{};   ///< rectifying rotation
  std::array<double, 12> p{};  ///< rectified projection; p[3] = Tx = -fx' * baseline (right)
  std::uint32_t binning_x = 0;  ///< 0 = no binning, as ROS drivers publish
  std::uint32_t binning_y = 0;
  std::uint32_t roi_x_offset = 0;  ///< roi all zero = full resolution
  std::uint32_t roi_y_offset = 0;
  std::uint32_t roi_height = 0;
  std::uint32_t roi_width = 0;
  bool roi_do_rectify = false;
};

/// The stereo pair. Defaults: a 5.0 mm baseline and a right camera whose intrinsics differ
/// slightly from the left one's (no two real lenses match), as after a calibration.
struct StereoCameraConfig {
  CameraModelConfig left{};
  CameraModelConfig right{720, 576, 832.7, 836.1, 352.4, 290.1, -0.098, 0.055, -0.0006, 0.0004,
                          0.0};
  double baseline_m = 0.005;  ///< right optical centre at +baseline along x of the left camera
};

/// The pair as the simulator uses it. The left camera's optical frame is the world's camera
/// frame C; the right camera is translated by +baseline along x_C with the same orientation
/// (parallel optical axes), so T_left_right is a pure translation.
///
/// CameraInfo convention (ROS stereo, "raw" camera_info of an ideally mounted pair): K and D
/// are each camera's own intrinsics; because the optical axes are parallel the rectifying
/// rotations are identity (R = I for both); both rectified cameras share the left camera's
/// K as K' (so that rectified rows align and the two P differ only in Tx):
/// P_left = K' [I | 0], P_right = K' [I | (-baseline, 0, 0)], i.e. P_right[3] = Tx =
/// -fx' * baseline. cv::initUndistortRectifyMap(K, D, R, P) then produces an exactly
/// rectified pair with disparity = fx' * baseline / z.
struct StereoCamera {
  CameraModel left;
  CameraModel right;
  double baseline_m = 0.0;
  Pose T_left_right = Pose::Identity();
  CameraInfo left_info;
  CameraInfo right_info;
};

/// Builds the pair; throws std::invalid_argument naming the field on bad input.
StereoCamera make_stereo_camera(const StereoCameraConfig& config = {});

/// The calibration YAML of camera_calibration_parsers (what a ROS camera driver loads from
/// camera_info_url) for one camera of the pair.
std::string camera_calibration_yaml(const CameraInfo& info, const std::string& camera_name);

}  // namespace endoscan::sim
