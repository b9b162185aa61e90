#pragma once
/// @file snapshot.hpp
/// `endoscan sim snapshot`: what every simulated device sees at one probe pose, as files.

#include "endoscan/core/status.hpp"
#include "endoscan/sim/world.hpp"

#include <string>

namespace endoscan::sim {

/// Where to put the probe and where to write.
struct SnapshotOptions {
  std::string scenario_file;
  std::string out_dir;
  double tip_x_mm = 0.0;       ///< tissue-frame point under the probe
  double tip_y_mm = 0.0;
  double standoff_um = 0.0;    ///< tip above the surface along the normal (negative: pressed in)
};

/// Builds the scenario's world, drives the simulated arm (enable, home, move_cp) until the
/// probe tip reaches the requested pose, and writes left.png, right.png (bgr8 as published),
/// depth.tiff (left depth, float metres, tissue only), pcle.png (the endomicroscope frame) and
/// surface.ply (the tissue mesh in the camera frame), calibration.yaml (the pair's exact
/// stereo calibration, for `endoscan stereo --calib`) and truth.yaml (true poses and the
/// arm's reported pose).
core::Status write_snapshot(const SnapshotOptions& options);

/// Drives `world`'s arm through its CRTK interface until the tip is at `T_camera_tip`
/// (within the arm's own error): what a perfect kinematics-only controller would do.
core::Status move_tip_to(World& world, const Pose& T_camera_tip);

}  // namespace endoscan::sim
