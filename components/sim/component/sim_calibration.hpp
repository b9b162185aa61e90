#pragma once
/// @file sim_calibration.hpp
/// The simulated laparoscope's exact camera_info as a stereo calibration file's contents.

#include "endoscan/sim/camera_model.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

namespace endoscan::sim {

/// What a perfect calibration of the simulated pair would give: each camera's K, D, R, P as
/// its camera_info publishes them, and the right camera at +baseline along x.
stereo::StereoCalibration exact_calibration(const StereoCamera& camera);

}  // namespace endoscan::sim
