#pragma once
/// @file ar_overlay.hpp
/// The paper's AR view: the current pCLE frame drawn onto a plane the camera sees (the probe
/// marker's), perspective-correct, over the camera image.

#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace endoscan::viewer {

/// Options of overlay_on_plane(), with their defaults.
struct OverlayOptions {
  double size_m = 0.006;    ///< side of the square the frame covers on the plane, default 6 mm
  double opacity = 0.85;    ///< of the frame over the camera image, default 0.85 (0-1)
  bool disc = true;         ///< only the fibre bundle's disc, as the frame is imaged
};

/// Draws `frame` (the pCLE image, CV_8UC1) onto `image` (the camera's, CV_8UC3, drawn in
/// place) as a square of size_m centred on the origin of the plane T_camera_plane (its x and y
/// axes along the frame's columns and rows), through the pinhole `K` (3x3, pixels; distortion
/// left out). Errors, `image` untouched: empty or wrong-type images, a non-finite pose, a
/// corner at or behind the camera.
core::Status overlay_on_plane(const cv::Mat& frame, const Eigen::Matrix3d& K, const Eigen::Isometry3d& T_camera_plane,
                              const OverlayOptions& options, cv::Mat* image);

}  // namespace endoscan::viewer
