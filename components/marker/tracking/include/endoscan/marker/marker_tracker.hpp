#pragma once
/// @file marker_tracker.hpp
/// The marker tracker: raw camera images in, the marker's pose T_C^M (with covariance and a
/// status that says why when there is none) out. The algorithm behind marker_tracker.

#include "endoscan/core/status.hpp"
#include "endoscan/marker/dot_detector.hpp"
#include "endoscan/marker/dot_tracker.hpp"
#include "endoscan/marker/marker.hpp"
#include "endoscan/marker/pattern_identifier.hpp"
#include "endoscan/marker/pose_estimator.hpp"
#include "endoscan/marker/stereo_refiner.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace endoscan::marker {

/// Everything the tracker can be told; each step's struct documents its defaults. Here:
/// full identification again when fewer than 6 dots survive tracking, the track kept across
/// up to 5 failed frames (0.2 s at 25 Hz; Lucas-Kanade then starts from the last good frame),
/// dots that come back into view searched within 2.5 px of their projection, and mono poses.
/// Stereo, measured on simulated renders with an exact calibration (mean error against the
/// truth; tests/marker/tracking StereoVersusMono, tools/bench/bench_marker_tracking): 36 still
/// poses at 55-90 mm 0.0129 -> 0.0122 mm, 0.034 -> 0.034 deg (worst 0.17 -> 0.25 deg); 24
/// swaying frames at 60-75 mm 0.0114 -> 0.0084 mm, 0.026 -> 0.021 deg; for +0.6-0.8 ms a
/// frame. A few micrometres at best, far below the probe-tip calibration's error, while a real
/// pair's extrinsic error would enter the joint fit: not worth depending on both images.
struct TrackerOptions {
  DotDetectorOptions detector;
  PatternIdentifierOptions identifier;
  DotTrackerOptions tracker;
  PoseEstimatorOptions pose;
  StereoRefinerOptions stereo;
  int min_tracked_dots = 6;  ///< (pose.min_dots if that is larger)
  int max_coast_frames = 5;
  double recover_shift_px = 2.5;
  bool use_stereo = false;
};

/// Why a frame has (or has not) a pose. kTracking: followed from the previous frame;
/// kReacquired: found by full detection and identification (first frame, after a loss).
enum class TrackStatus {
  kTracking,
  kReacquired,
  kNoMarker,
  kTooFewDots,
  kAmbiguous,
  kHighResidual,
  kJump,
  kBadImage,
  kNotInitialised
};

/// "tracking", "reacquired", "no_marker", "too_few_dots", "ambiguous", "high_residual",
/// "jump", "bad_image", "not_initialised".
const char* track_status_name(TrackStatus status);

/// One frame's answer. The pose, covariance and correspondences mean something only if
/// pose_valid(); the timings always do.
struct MarkerObservation {
  TrackStatus status = TrackStatus::kNotInitialised;
  std::string message;  ///< why, for the status topic
  bool pose_valid() const {
    return status == TrackStatus::kTracking || status == TrackStatus::kReacquired;
  }
  Eigen::Isometry3d T_camera_marker = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  ///< ROS order
  int dots_used = 0;
  double reprojection_rms_px = 0.0;
  bool used_stereo = false;
  int dots_right = 0;                  ///< right-image dots in the stereo refinement
  std::vector<int> model_index;        ///< the correspondences (left image, raw pixels)
  std::vector<cv::Point2f> pixels_left;
  double detect_ms = 0.0;              ///< detection + identification, or windowed refinement
  double track_ms = 0.0;               ///< Lucas-Kanade
  double pnp_ms = 0.0;                 ///< PnP, checks and stereo refinement
};

/// "field: reason" for the first bad option (the field as in TrackerOptions, e.g.
/// "pose.max_rms_px: must be > 0, got -1"), ok otherwise.
core::Status validate_tracker_options(const TrackerOptions& options);

/// Tracks the probe's dot marker in the left raw image (optionally refined with the right):
/// DotDetector -> PatternIdentifier -> PoseEstimator on the first frame and after a loss;
/// DotTracker (Lucas-Kanade + windowed re-detection) -> PoseEstimator while tracking, with
/// dots that return to view picked up at their projection. Falls back to full
/// identification in the same frame when tracking keeps too few dots or its pose fails a
/// check; keeps the last good frame for a few failed frames so the track resumes by itself.
/// Never reports a pose it cannot vouch for: every failure is an explicit status with a
/// message. Not thread-safe; one per camera.
class MarkerTracker {
 public:
  MarkerTracker();
  ~MarkerTracker();
  MarkerTracker(MarkerTracker&&) noexcept;
  MarkerTracker& operator=(MarkerTracker&&) noexcept;

  /// Validates options and calibration (message names what is wrong) and resets the track.
  core::Status init(const Marker& marker, const stereo::StereoCalibration& calibration,
                    const TrackerOptions& options);
  /// `left`: raw bgr8 or mono8 image of the calibration's size; `right` may be empty (mono).
  MarkerObservation track(const cv::Mat& left, const cv::Mat& right);
  /// Forgets the track: the next frame is identified from scratch.
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace endoscan::marker
