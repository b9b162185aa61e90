#pragma once
/// @file probe_rotation.hpp
/// `endoscan calibrate probe-rotation`, the DDS-free part: R_D^I, the pCLE image's rotation
/// about the probe axis z_D, from a line scan. The tip's planned in-plane displacements (tip
/// frame D) are compared with the mosaic's displacements over the same intervals (mosaic
/// frame I), and the angle is written as the mosaicker's image_rotation_deg.
///
/// Convention (the mosaicker's): T_D^I = Rz(theta), so a displacement m in I is Rz(theta) m
/// in D. The fit finds the theta that best maps the mosaic's displacements onto the tip's;
/// the simulator's pcle.image_rotation_deg = theta produces exactly that image.

#include "endoscan/core/status.hpp"
#include "endoscan/scan/timed_path.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace endoscan::cli {

/// One interval of the scan: where the plan moved the tip and where the mosaic says the frame
/// centre went over the same time.
struct RotationSample {
  double tip_x_um = 0.0;      ///< planned displacement along x_D
  double tip_y_um = 0.0;      ///< planned displacement along y_D
  double mosaic_dx_um = 0.0;  ///< sum of the valid MosaicShift dx_um over the interval (frame I)
  double mosaic_dy_um = 0.0;  ///< sum of the valid MosaicShift dy_um
};

/// When a fit is refused. Defaults suit a 240 um pCLE field registered to ~0.1 um.
struct RotationFitOptions {
  int min_samples = 3;           ///< in [2, 1e6]
  double min_motion_um = 50.0;   ///< root-sum-square of the tip displacements, at least
  double min_scale = 0.2;        ///< |I| / |D| below this: the mosaic did not follow the tip
  double mirror_ratio = 0.5;     ///< mirrored when its rms residual is below this x the rotation's
  double min_spread = 0.1;       ///< minor / major axis of the tip motion to test for a mirror
};

/// The least-squares rotation (and scale) mapping the mosaic's displacements onto the tip's:
/// Rz(theta) m ~ scale d. `rms_residual_um` is |Rz(theta) m - scale d| over the samples
/// (mosaic um). The mirror fit is the same with the mosaic's y flipped; it can only be told
/// from a rotation when the tip moved along two directions (`mirror_tested`).
struct RotationFit {
  double image_rotation_deg = 0.0;  ///< theta in (-180, 180]: the mosaicker's image_rotation_deg
  double scale = 0.0;               ///< |I| / |D|: ~1 for a calibrated mosaic following the plan
  double rms_residual_um = 0.0;
  int samples = 0;
  double motion_um = 0.0;           ///< root-sum-square of the tip displacements
  bool mirror_tested = false;       ///< the tip moved along two directions
  bool mirrored = false;            ///< the mirror fit is clearly better: not a rotation
  double mirror_rotation_deg = 0.0; ///< theta of the mirror fit (y of I flipped first)
  double mirror_rms_residual_um = 0.0;
};

/// Fits theta = atan2(sum cross(m, d), sum dot(m, d)). Errors, naming the cause: too few
/// samples, a non-finite one, too little tip motion, a mosaic that barely moved; and a mirror
/// image (out is then filled, so the caller can report it, but no rotation is to be used).
core::Status fit_image_rotation(const std::vector<RotationSample>& samples, RotationFit* out,
                                const RotationFitOptions& options = {});

/// One /mosaic/shift message, as the fit needs it.
struct StampedShift {
  std::int64_t stamp_ns = 0;
  double dx_um = 0.0;
  double dy_um = 0.0;
  bool valid = false;
};

/// Cuts the scan into samples at least `interval_s` long, from valid frame to valid frame (a
/// valid dx is measured since the previous valid frame, so invalid frames in between are
/// bridged): the mosaic part sums the valid shifts after the sample's first frame up to its
/// last, the tip part is the planned displacement between those two stamps, in the tip frame
/// at the first one (x, y; the probe axis part is dropped). Only shifts stamped within the
/// path's times (shifted later by `path_delay_s`, for a servo that lags the plan) are used;
/// `shifts` must be in stamp order. Errors: empty path, interval_s <= 0, unordered stamps.
core::Status rotation_samples(const scan::TimedPath& path, const std::vector<StampedShift>& shifts,
                              double interval_s, double path_delay_s, std::vector<RotationSample>* out);

/// Writes the ROS 2 parameter file the mosaicker loads (`mosaicker: ros__parameters:
/// image_rotation_deg: theta`), with the fit's numbers and `created` (UTC now when empty) in
/// comments. Refuses a mirrored fit. Creates parent folders.
core::Status write_probe_rotation_yaml(const std::string& path, const RotationFit& fit,
                                       const std::string& created = "");
/// Reads image_rotation_deg back from such a file; checks it is a finite number in [-180, 180].
core::Status read_probe_rotation_yaml(const std::string& path, double* image_rotation_deg);

}  // namespace endoscan::cli
