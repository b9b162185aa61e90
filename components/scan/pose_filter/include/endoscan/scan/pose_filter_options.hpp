#pragma once
/// @file pose_filter_options.hpp
/// Parameters of the probe pose Kalman filter, with documented units, defaults and ranges.

#include "endoscan/core/status.hpp"

#include <cstdint>

namespace endoscan::scan {

/// How a camera and a pCLE measurement that fall in the same filter step are combined.
enum class FusionMode {
  /// One Kalman update after the other, each at its own stamp (measured better; default).
  kSequential,
  /// The paper's form: both gains from the same prior, x+ = x- + (K_c e_c + K_p e_p) / 2,
  /// P+ = ((I - K_c C_c) P- + (I - K_p C_p) P-) / 2, at the later of the two stamps.
  kAveraged,
};

/// Kalman filter parameters. Noise is given as standard deviations (sd) or as the spectral
/// density (psd) of the white acceleration driving the constant-velocity model, so that
/// Q = q [dt^3/3, dt^2/2; dt^2/2, dt] per axis over a sample interval dt. Defaults suit a
/// probe scanning at about 1 mm/s, the marker tracker's noise (0.05 mm, 0.3 deg) and the
/// mosaicker's (a few um). validate_pose_filter_options() gives each field's range.
struct PoseFilterOptions {
  FusionMode fusion = FusionMode::kSequential;
  /// Acceleration psd, translation, m^2/s^3, in (0, 1]. 2e-8: near the best for camera only
  /// (3e-8) and fused (1e-9) on the tests' 0.8 mm/s raster.
  double accel_psd_translation = 2e-8;
  /// Acceleration psd, Euler angles, rad^2/s^3, in (0, 10]; the best on the tests' 3 deg/s.
  double accel_psd_rotation = 3e-5;
  /// Camera position sd per axis, m, in (0, 0.1]; used when a measurement has no covariance.
  double camera_position_sd_m = 5e-5;
  /// Camera orientation sd per Euler angle, rad, in (0, 1]; likewise.
  double camera_orientation_sd_rad = 0.3 * 3.14159265358979323846 / 180.0;
  /// pCLE in-plane position sd per axis, m, in (0, 0.01].
  double pcle_position_sd_m = 2e-6;
  /// Beyond the paper: estimate a per-region offset of the pCLE position (mosaic drift, the
  /// error of T_C^I's origin) as two extra random-walk states. Off: the paper's 12 states.
  bool estimate_pcle_offset = true;
  /// Offset sd when a region starts, m, in (0, 0.01].
  double pcle_offset_initial_sd_m = 5e-5;
  /// Offset random-walk psd, m^2/s, in (0, 1e-6] (1e-11: about 3 um of drift per s^0.5).
  double pcle_offset_psd = 1e-11;
  /// A pCLE position whose innovation lies beyond this many standard deviations (Mahalanobis,
  /// in [0, 1000]; 0: no gate) is a jump of the mosaic, not of the probe (a false match, a
  /// frame placed at the camera's estimate): the offset states take it up at once, with their
  /// initial sd again, and the position stays. Without offset states it is ignored. Default 8:
  /// a probe moves ~12 um between frames at 1 mm/s, a mosaic's false match 0.1-0.9 mm.
  double pcle_gate_sigma = 8.0;
  /// Velocity sd at initialisation, m/s, in (0, 1].
  double initial_velocity_sd_mps = 2e-3;
  /// Euler rate sd at initialisation, rad/s, in (0, 10].
  double initial_rate_sd_radps = 0.05;
  /// History kept for late measurements, s, in [0.01, 5]; older ones are rejected.
  double window_s = 0.5;
  /// Averaged mode: camera and pCLE stamps at most this far apart share a step, s, in
  /// [0, 0.05]. Default: half the pCLE period at 80 Hz.
  double pair_tolerance_s = 0.00625;
  /// estimate_at() refuses to predict further than this past the newest measurement, s,
  /// in (0, 10]: a stale estimate must not look fresh.
  double max_prediction_s = 0.5;
};

/// Ok, or an error naming the field, its value and the allowed range.
core::Status validate_pose_filter_options(const PoseFilterOptions& options);

}  // namespace endoscan::scan
