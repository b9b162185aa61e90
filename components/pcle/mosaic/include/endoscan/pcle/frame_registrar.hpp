#pragma once
/// @file frame_registrar.hpp
/// Translation between two core-removed pCLE frames: zero-mean NCC, coarse to fine, with
/// sub-pixel refinement and a confidence.

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace endoscan::pcle {

/// Defaults for 300x300 frames at 80 Hz (probe speeds up to ~3 mm/s, 10 px per frame).
struct FrameRegistrarOptions {
  int template_px = 96;         ///< square template; must fit, with the offset, inside the disc
  int search_px = 24;           ///< search radius around the prediction (searched at half res)
  int fine_search_px = 2;       ///< searches no wider than this skip the coarse stage
  int fine_max_travel_px = 8;   ///< the full-resolution hill-climb may go this far from its start
  int refine_iterations = 4;    ///< Lucas-Kanade steps after the NCC peak (0: parabola only)
  double refine_stop_px = 0.005;  ///< stop refining when a step is smaller than this
  /// Frames are divided by their own low-pass at this sigma before matching, so coarse
  /// patterns fixed to the frame (vignetting, the flat field's leftovers, uneven contact)
  /// cancel instead of pulling the match toward zero shift. 0: off.
  double normalise_sigma_px = 20.0;
  double min_ncc = 0.5;         ///< lower NCC peak: low confidence, frame rejected
  double min_sharpness = 0.002; ///< peak minus the NCC 2 px away: a flat peak is ambiguous
  double min_mean_dn = 12.0;    ///< darker frame: out of contact
  double min_texture_dn = 1.5;  ///< lower sd of the core-removed centre: no texture to track
  /// Largest |offset| between the two frame centres that still leaves the template inside
  /// both discs (the template is placed in the middle of the overlap).
  double max_offset_px = 130.0;
  /// Coherence of the frame's structure tensor ((l1 - l2) / (l1 + l2) over the central
  /// edge_window_px) from which it shows an edge rather than texture: a lone straight line,
  /// along which the shift cannot be measured (the aperture problem). Rendered grid frames on
  /// a line measure 0.56-0.81, between the lines 0.05-0.30; tissue 0.01-0.28. Above 1 (the
  /// default): off, because the outside estimate that gives the motion along the edge overshoots
  /// at a raster's row ends; 0.6 to try it.
  double edge_coherence = 1.5;
  int edge_window_px = 200;
};

/// A frame ready for matching (CV_32F, locally normalised, mean ~100) and, optionally, its
/// half-resolution copy for the coarse search (built on the fly when empty).
struct PreparedFrame {
  cv::Mat full;
  cv::Mat half;
};

/// Result of matching one frame against a reference. offset_px: the current frame's pixel p
/// shows what the reference showed at p + offset_px, so the current frame's centre lies at
/// the reference's centre + offset_px (x right, y down).
struct PairMatch {
  bool found = false;
  cv::Point2d offset_px;
  double ncc = 0.0;        ///< zero-mean NCC at the integer peak
  double sharpness = 0.0;  ///< ncc minus the mean NCC 2 px from the peak
};

/// Zero-mean NCC of a template at whole-pixel offsets in a reference, each offset computed
/// once on demand (a hill-climb revisits its neighbours). Scratch of FrameRegistrar.
class NccSurface {
 public:
  void reset(const cv::Mat& templ, const cv::Mat& reference, cv::Point template_tl,
             cv::Point centre, int radius);
  /// NCC at an offset within radius of centre; -inf off the reference or beyond the radius.
  double at(cv::Point offset);

 private:
  double evaluate(cv::Point window_tl) const;

  cv::Mat zero_mean_;
  double norm_ = 0.0;
  cv::Mat reference_;
  cv::Point template_tl_;
  cv::Point centre_;
  int radius_ = 0;
  std::vector<double> values_;
};

/// Registers a frame against a reference frame (the previous frame, a recent reference or
/// an earlier keyframe) given a predicted offset. A template from the middle of the overlap
/// is located by zero-mean NCC, at half resolution over +-search_px by OpenCV's
/// TM_CCOEFF_NORMED when the prediction is poor, then at full resolution by a hill-climb
/// from the (coarse or predicted) offset; the integer peak is refined
/// by a 2D parabola and then by inverse-compositional Lucas-Kanade steps with gain and offset
/// normalisation, which removes the parabola's pixel-locking bias (it would accumulate over
/// hundreds of frames moving at constant speed). Also judges frames: dark (out of contact)
/// and textureless frames are rejected before matching. Stateless apart from scratch buffers.
class FrameRegistrar {
 public:
  explicit FrameRegistrar(const FrameRegistrarOptions& options = {});

  /// Normalises a core-removed CV_32FC1 frame into out (never aliasing it).
  void prepare(const cv::Mat& core_removed, PreparedFrame& out) const;

  /// Matches current against reference around predicted_px; search_px < 0 takes the
  /// options' radius, 0 skips the coarse search (for a good prediction).
  PairMatch match(const PreparedFrame& current, const PreparedFrame& reference,
                  cv::Point2d predicted_px, int search_px = -1) const;

  bool confident(const PairMatch& m) const;
  bool is_dark(const cv::Mat& raw) const;            ///< mean of the raw frame below threshold
  bool is_textureless(const cv::Mat& core_removed) const;
  /// The unit direction along the edge when the frame shows one (see edge_coherence), else none.
  std::optional<cv::Point2d> edge_direction(const PreparedFrame& frame) const;

  const FrameRegistrarOptions& options() const { return options_; }

 private:
  cv::Point coarse(const PreparedFrame& current, const PreparedFrame& reference,
                   cv::Point template_tl, cv::Point2d predicted_px, int search_px) const;
  PairMatch fine(const cv::Mat& current, const cv::Mat& reference, cv::Point template_tl,
                 cv::Point offset_px) const;
  cv::Point2d refine(const cv::Mat& templ, const cv::Mat& reference, cv::Point template_tl,
                     cv::Point2d offset_px) const;

  FrameRegistrarOptions options_;
  mutable cv::Mat score_;  ///< scratch: matchTemplate's result (coarse search)
  mutable NccSurface surface_;
  static const cv::Mat& half_of(const PreparedFrame& frame, cv::Mat& scratch);

  mutable cv::Mat reference_half_;  ///< scratch: half-resolution copies for coarse()
  mutable cv::Mat current_half_;
  mutable cv::Mat gx_;     ///< scratch: template gradients for refine()
  mutable cv::Mat gy_;
  mutable cv::Mat small_;  ///< scratch: the quarter-resolution low-pass
  mutable cv::Mat low_;
};

}  // namespace endoscan::pcle
