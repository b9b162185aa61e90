#pragma once
/// @file frame_quality.hpp
/// What one endomicroscope frame says about contact: how bright the tissue is (the axial
/// response: dark out of contact, full in contact) and how much texture contrast is left
/// (over-pressure squeezes the stain flat).

#include "endoscan/core/status.hpp"

#include <opencv2/core.hpp>

namespace endoscan::scan {

/// Parameters of measure_frame_quality().
struct FrameQualityOptions {
  /// Detector black level subtracted from every pixel (DN), default 6 (the real bundle: 5.6-8),
  /// range 0-100.
  double dark_offset_dn = 6.0;
  /// Radius of the analysed disc as a fraction of the frame's half width, default 0.85, range
  /// 0.2-1: the bundle's image circle is the whole frame; its rim vignettes.
  double disc_fraction = 0.85;
  /// Gaussian low-pass (pixels) applied before the contrast, default 3, range 0.5-20: removes
  /// the fibre honeycomb and shot noise (core spacing ~3.5 px), which would otherwise count
  /// as texture and never flatten under pressure.
  double smoothing_px = 3.0;
  /// Gaussian scale (pixels) of the local level the texture is measured against, default 8,
  /// range 2-50: the contrast is that of the texture finer than this (fibres, cells), not of
  /// structure as large as the view, such as a grid phantom's 0.1 mm ink lines and 0.2 mm holes
  /// or a vessel, whose coming and going would otherwise double or halve it where the contact
  /// did not change.
  double texture_scale_px = 8.0;
};

/// Ok, or an error naming the field, its value and the allowed range.
core::Status validate(const FrameQualityOptions& options);

/// The statistics of one frame inside the bundle disc.
struct FrameQuality {
  /// Mean above the black level (DN): the Lorentzian axial response times the tissue's
  /// brightness; ~0 out of contact.
  double mean_dn = 0.0;
  /// The fine texture's mean absolute deviation from its local level (the low-passed image
  /// minus its texture_scale_px blur) over the mean brightness above the black level: the
  /// tissue texture's contrast, independent of the brightness and of what share of the view is
  /// dark; falls with over-pressure (and with defocus blur).
  double contrast = 0.0;
  /// Standard deviation of the raw frame over the disc (DN): noise-floor check.
  double stddev_dn = 0.0;
};

/// Measures `mono8` (CV_8UC1, at least 16x16): the mean above the black level and the
/// texture contrast inside the central disc. Empty or wrong-type frames give an error and
/// leave `quality` alone. Costs ~1 ms for 300x300.
core::Status measure_frame_quality(const cv::Mat& mono8, const FrameQualityOptions& options,
                                   FrameQuality* quality);

}  // namespace endoscan::scan
