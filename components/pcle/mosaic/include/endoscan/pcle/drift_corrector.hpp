#pragma once
/// @file drift_corrector.hpp
/// Loop closure for the mosaic: where the path comes back near earlier frames, register
/// against them and pull the accumulated drift out.

#include "endoscan/pcle/frame_registrar.hpp"

#include <cstdint>
#include <vector>

namespace endoscan::pcle {

/// Defaults for raster rows or spiral rings up to ~120 px apart on 300 px frames.
struct DriftCorrectorOptions {
  double keyframe_spacing_px = 40.0;  ///< a new keyframe when none is this close
  int min_age_frames = 60;            ///< younger keyframes are the path just travelled
  double max_offset_px = 120.0;       ///< keyframes farther from the estimate are not tried
  double min_ncc = 0.7;               ///< a loop closure must be better than a plain match
  double gain = 0.35;                 ///< share of the discrepancy corrected per closure
  double max_correction_px = 5.0;     ///< larger discrepancies are taken as false matches
  int check_every_frames = 4;         ///< closure attempts on every n-th frame (cost)
  std::size_t max_keyframes = 1024;   ///< memory cap (~0.36 MB per 300x300 keyframe)
};

/// Outcome of one observation: the correction to add to the position (zero unless matched).
struct DriftObservation {
  bool matched = false;
  cv::Point2d correction_px;
  cv::Point2d position_px;  ///< relocalise(): the frame's position in the mosaic
  double ncc = 0.0;
  int keyframe = -1;  ///< index of the keyframe matched
};

/// Keeps keyframes (core-removed frames with their mosaic positions, one per
/// keyframe_spacing_px of path) and, when the current frame's estimated position is near a
/// keyframe that is at least min_age_frames old (the previous raster row, the previous
/// spiral ring), registers the frame against it over a small drift window. The position the
/// keyframe implies is compared with the estimate and a share (gain) of the difference is
/// returned as a correction: a smoothed correction toward the older, less drifted part of
/// the path, rather than a full pose graph (the blended mosaic is not re-rendered). Keyframe
/// positions are kept as they were estimated. relocalise() finds a lost frame among them.
class DriftCorrector {
 public:
  explicit DriftCorrector(const DriftCorrectorOptions& options = {});

  /// After a frame was registered at position_px: maybe adds it as a keyframe, maybe
  /// registers it against an old keyframe and returns a correction.
  DriftObservation observe(const FrameRegistrar& registrar, const PreparedFrame& frame,
                           cv::Point2d position_px, std::int64_t frame_index);
  /// For a frame that could not be registered against its reference: the best confident
  /// match against keyframes within max_offset_px of guess_px, searched over +-search_px.
  /// Returns the frame's position, or matched = false.
  DriftObservation relocalise(const FrameRegistrar& registrar, const PreparedFrame& frame,
                              cv::Point2d guess_px, int search_px) const;
  void reset();

  std::size_t keyframe_count() const { return keyframes_.size(); }
  const DriftCorrectorOptions& options() const { return options_; }

 private:
  struct Keyframe {
    PreparedFrame frame;
    cv::Point2d position_px;
    std::int64_t index = 0;
  };
  int nearest(cv::Point2d position_px, std::int64_t max_index, double* distance) const;
  void maybe_add(const PreparedFrame& frame, cv::Point2d position_px, std::int64_t index);

  DriftCorrectorOptions options_;
  std::vector<Keyframe> keyframes_;
};

}  // namespace endoscan::pcle
