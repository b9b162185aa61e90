#pragma once
/// @file mosaicker.hpp
/// The mosaicking pipeline behind one call per pCLE frame.

#include "endoscan/pcle/core_remover.hpp"
#include "endoscan/pcle/drift_corrector.hpp"
#include "endoscan/pcle/frame_registrar.hpp"
#include "endoscan/pcle/mosaic_canvas.hpp"

#include <endoscan/core/status.hpp>

#include <cstdint>
#include <string>
#include <optional>
#include <vector>

namespace endoscan::pcle {

/// Why a frame was (not) used.
enum class MosaicStatus {
  kOk,             ///< registered and blended
  kFirstFrame,     ///< started the region at (0, 0)
  kRelocalised,    ///< found again (after a lost frame) against a keyframe, blended
  kPlaced,         ///< after a gap nothing registered across: placed at the outside estimate, blended
  kBadInput,       ///< wrong type or size: nothing changed
  kDark,           ///< out of contact: position held, mosaic kept
  kLowTexture,     ///< nothing to register on: position held
  kLowConfidence,  ///< NCC peak too low or flat: position held, next frame searched wider
  kJump,           ///< shift beyond max_shift_px: position held, next frame searched wider
};

const char* to_string(MosaicStatus status);

/// Per-frame result. Positions are of the frame's centre in mosaic pixels (= input pixels),
/// relative to the region's first frame, x right, y down.
struct MosaicStep {
  bool valid = false;
  MosaicStatus status = MosaicStatus::kBadInput;
  std::string message;          ///< empty when ok; otherwise what happened and what to do
  double dx_px = 0.0;           ///< measured by registration since the last valid frame
  double dy_px = 0.0;
  double x_px = 0.0;            ///< cumulative, with loop closures (held when invalid)
  double y_px = 0.0;
  double ncc = 0.0;             ///< zero-mean NCC of the registration (0 when none)
  bool loop_closure = false;    ///< a loop closure moved the position on this frame
  /// x_px, y_px include loop-closure corrections: they are no longer the sum of the
  /// increments dx_px, dy_px (MosaicShift's drift_corrected). Stays true in the region.
  bool drift_corrected = false;
  std::int64_t stamp_ns = 0;
  std::int64_t frame_index = 0; ///< frames seen in this region, bad ones included
};

/// Everything the mosaicker needs; the sub-options keep their own documented defaults.
struct MosaickerOptions {
  int frame_width_px = 300;     ///< frames of another size are rejected (kBadInput)
  int frame_height_px = 300;
  double fov_um = 240.0;        ///< field of view across the frame width
  double max_shift_px = 40.0;   ///< larger change from the predicted motion: kJump
  int lost_search_px = 60;      ///< search radius for the first frame after a lost one
  /// The first frame after a lost one needs this NCC (registrar.min_ncc for the others): across
  /// a gap the constant-velocity check is gone, and on sparse structure (a grid's lines) weak
  /// peaks are mostly false matches, which would misplace everything registered after them.
  double lost_min_ncc = 0.7;
  /// Share of its distance to the outside estimate (expect_near()) by which each registered
  /// frame, and the recent frames it registers against, move toward that estimate: the
  /// estimate's slow part anchors the mosaic, registration keeps the fine motion. Registration
  /// chains drift apart between gaps (each run in contact sits ~25 um from the truth on the grid
  /// phantom), while the camera's error changes slowly (~15 um). 0.02 at 80 Hz: a time constant
  /// of 0.6 s. 0: off.
  double estimate_pull = 0.02;
  /// A frame stamped this much after the previous one comes after a gap (frames dropped on the
  /// way, or a stalled consumer): the probe moved an unknown amount, so it is searched and
  /// accepted as after a lost frame. 4 frame periods at 80 Hz.
  std::int64_t max_frame_gap_ns = 50'000'000;
  /// Frames are registered against a reference frame kept while it stays between
  /// reference_min_px and reference_max_px from the predicted position; then the recent frame
  /// nearest reference_target_px (and at least reference_min_px away) becomes the reference.
  /// The fixed-pattern residue pulls toward zero shift only within a few px of it; errors add
  /// up per change of reference, not per frame; and consecutive frames share their
  /// reference's error, so the track does not jitter between chains of references.
  double reference_min_px = 12.0;
  double reference_target_px = 20.0;
  double reference_max_px = 45.0;
  int history_frames = 32;        ///< recent frames kept as reference candidates
  double history_step_px = 2.0;   ///< a frame enters the history once this far from the last
  bool drift_correction = true;
  CoreRemoverOptions core;
  FrameRegistrarOptions registrar;
  MosaicCanvasOptions canvas;   ///< frame size and fov are taken from the fields above
  DriftCorrectorOptions drift;
};

/// Facade: core removal, registration against a recent reference frame at a useful
/// distance (constant-velocity prediction, coarse to fine NCC, sub-pixel refinement), drift correction against old
/// keyframes and feathered blending, one process() call per frame. Bad frames never touch
/// the mosaic: wrong type or size returns kBadInput; a dark (out of contact), textureless,
/// low-confidence or jumping frame returns valid = false and holds the position at the last
/// valid value. The next frame is then searched over +-lost_search_px around that held
/// position against the recent frames, and if that fails against the stored keyframes
/// near it (kRelocalised); until one succeeds the frames stay invalid and the mosaic is kept.
/// If the probe landed somewhere unrelated, call reset() to start a new region. While lost,
/// predict_lost_position() gives an outside estimate of where the probe is (the camera's track
/// across a dark gap, which can be longer than the field of view): the frame is then searched
/// around it instead of the held position, against the recent frames and the keyframes, and
/// if nothing registers it is placed there (kPlaced) rather than stacked onto the held one.
class Mosaicker {
 public:
  explicit Mosaicker(const MosaickerOptions& options = {});

  MosaicStep process(const cv::Mat& frame, std::int64_t stamp_ns);
  void reset();  ///< a new region: empty canvas, position 0, keyframes dropped
  /// Where the next frame lies, mosaic px, by an outside estimate; used only if that frame
  /// comes after a lost one (or after a gap in the stamps), for the next process() call only.
  void predict_lost_position(cv::Point2d position_px) { lost_prediction_px_ = position_px; }
  /// An outside estimate of where the next frame lies, trusted to within gate_px: a frame that
  /// registration puts farther away is placed at the estimate instead (kPlaced), and tracking
  /// goes on from there. For the next process() call only. It catches what registration cannot
  /// see for itself: a slide along a lone straight edge (the aperture problem) or a match to
  /// the wrong period of a regular pattern. A frame within the gate moves toward it by
  /// estimate_pull.
  void expect_near(cv::Point2d position_px, double gate_px) {
    expected_px_ = position_px;
    expected_gate_px_ = gate_px;
  }
  /// The outside estimate exists but is late (its source fell behind): if the next frame comes
  /// after a lost one or a gap in the stamps, it is rejected rather than registered unchecked.
  /// For the next process() call only.
  void estimate_missing() { estimate_missing_ = true; }
  bool lost() const { return lost_; }

  const MosaicCanvas& canvas() const { return canvas_; }
  cv::Mat canvas_image() const { return canvas_.image(); }
  /// MosaicCanvas::preview(): the canvas reduced to at most max_px per side, kept up to date.
  const cv::Mat& canvas_preview(int max_px, int* factor) { return canvas_.preview(max_px, factor); }
  cv::Point2d canvas_origin_px() const { return canvas_.origin_px(); }
  double um_per_px() const { return options_.fov_um / options_.frame_width_px; }
  cv::Point2d position_px() const { return position_px_; }
  const MosaickerOptions& options() const { return options_; }
  std::size_t keyframe_count() const { return drift_.keyframe_count(); }

 private:
  core::Status check_input(const cv::Mat& frame) const;
  MosaicStep reject(MosaicStep step, MosaicStatus status, std::string message);
  MosaicStep start(MosaicStep step);
  bool register_frame(MosaicStep& step);
  bool register_at_prediction(MosaicStep& step);
  bool confident_after_gap(const PairMatch& m) const;
  cv::Point2d across_edge_only(cv::Point2d position_px) const;
  MosaicStep process_frame(const cv::Mat& frame, MosaicStep step);
  void accept(MosaicStep& step, cv::Point2d position_px);
  cv::Point2d close_loop(MosaicStep& step, cv::Point2d position_px);
  cv::Point2d pull_toward_estimate(cv::Point2d position_px, bool overruled);
  int choose_reference(cv::Point2d predicted_px) const;
  int sticky_reference(cv::Point2d predicted_px) const;
  void remember(cv::Point2d position_px);

  struct HistoryEntry {
    PreparedFrame frame;
    cv::Point2d position_px;
    bool used = false;
  };

  MosaickerOptions options_;
  CoreRemover core_;
  FrameRegistrar registrar_;
  MosaicCanvas canvas_;
  DriftCorrector drift_;
  cv::Mat core_removed_;
  PreparedFrame current_;
  std::vector<HistoryEntry> history_;  ///< ring of recent frames (references)
  std::size_t next_slot_ = 0;
  int last_slot_ = -1;
  int reference_slot_ = -1;    ///< the reference of the previous frame, kept while in range
  cv::Point2d position_px_;    ///< last valid position
  cv::Point2d velocity_px_;    ///< last incremental shift, for the prediction
  bool lost_ = false;
  std::optional<cv::Point2d> lost_prediction_px_;  ///< predict_lost_position(), for one process() call
  std::optional<std::int64_t> last_stamp_ns_;      ///< the previous frame's, for max_frame_gap_ns
  std::optional<cv::Point2d> expected_px_;         ///< expect_near(), for one process() call
  double expected_gate_px_ = 0.0;
  bool estimate_missing_ = false;                  ///< estimate_missing(), for one process() call
  std::optional<cv::Point2d> edge_direction_;      ///< the current frame's, when it shows a lone edge
  bool drift_applied_ = false;  ///< some loop closure has moved this region's positions
  int tracked_frames_ = 0;     ///< valid frames in a row: the prediction is good from 2 on
  std::int64_t frame_index_ = 0;
};

}  // namespace endoscan::pcle
