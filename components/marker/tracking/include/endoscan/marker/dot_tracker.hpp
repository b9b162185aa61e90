#pragma once
/// @file dot_tracker.hpp
/// Step 3 of the marker tracker: follows identified dots from frame to frame.

#include "endoscan/marker/dot_detector.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace endoscan::marker {

/// Lucas-Kanade settings. Defaults: a 21 px window over 3 pyramid levels (follows ~60 px of
/// motion a frame), points whose backward track misses their start by more than 1 px
/// dropped, the flow computed on a crop 80 px beyond the dots, and a tracked point's dot
/// accepted within 3 px of where the flow put it.
struct DotTrackerOptions {
  int lk_window_px = 21;
  int lk_pyramid_levels = 3;
  double max_forward_backward_px = 1.0;
  int crop_margin_px = 80;
  double max_refine_shift_px = 3.0;
};

/// One identified dot in one image: which model dot, where, and how large (for the window
/// that looks for it next time).
struct TrackedDot {
  int model_index = -1;
  cv::Point2f pixel{0.0F, 0.0F};
  double diameter_px = 0.0;
};

/// Moves each identified dot of the previous frame into the current one by pyramidal
/// Lucas-Kanade (cv::calcOpticalFlowPyrLK on a crop around the marker, forward and backward,
/// so points that slid onto an occluder or off the plate are dropped), then re-centres it
/// with the dot detector in a small window around the flow's estimate, so the dot's
/// position is the blob's unbiased centroid rather than wherever the flow drifted. A dot is
/// kept only if both steps find it. refine() does the windowed step alone for predicted
/// positions (dots coming back into view). Keeps work buffers: not thread-safe.
class DotTracker {
 public:
  DotTracker(const DotTrackerOptions& options, const DotDetectorOptions& detector);

  /// `previous_grey`/`grey`: mono8 frames of one size. Returns the dots found again (a subset
  /// of `previous`, same model indices); the flow's and the refinement's cost in ms.
  std::vector<TrackedDot> track(const cv::Mat& previous_grey, const cv::Mat& grey,
                                const std::vector<TrackedDot>& previous, double* flow_ms,
                                double* refine_ms);

  /// For each prediction, the dot within `max_shift_px` of it, if any.
  std::vector<TrackedDot> refine(const cv::Mat& grey, const std::vector<TrackedDot>& predicted,
                                 double max_shift_px);

  const DotTrackerOptions& options() const { return options_; }

 private:
  std::vector<cv::Point2f> flow(const cv::Mat& previous_grey, const cv::Mat& grey,
                                const std::vector<cv::Point2f>& from, std::vector<bool>* ok) const;

  DotTrackerOptions options_;
  DotDetector detector_;
};

}  // namespace endoscan::marker
