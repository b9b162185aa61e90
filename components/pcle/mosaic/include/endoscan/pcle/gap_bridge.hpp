#pragma once
/// @file gap_bridge.hpp
/// Where a pCLE frame lies in the mosaic by the camera's track of the probe tip: what places
/// the first frame after a contact gap or an untextured stretch, which registration cannot.

#include <Eigen/Geometry>
#include <opencv2/core/types.hpp>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

namespace endoscan::pcle {

/// Defaults for a 25 Hz marker track with tens of ms of latency and 80 Hz pCLE frames.
struct GapBridgeOptions {
  /// The line fit that gives the tip at a frame's stamp takes the poses up to fit_after_ns
  /// after the stamp (those that have arrived) and fit_span_ns back from the newest of them:
  /// the newest pose is older than the frame (the marker's latency, or a consumer that fell
  /// behind), and a mean of past poses would lag the moving probe. Short, because at a
  /// raster's row ends the line through older poses overshoots the turn (by ~100 um at 0.2 s).
  std::int64_t fit_span_ns = 120'000'000;
  std::int64_t fit_after_ns = 80'000'000;
  std::int64_t max_extrapolation_ns = 150'000'000;  ///< newest pose older than this: no estimate
  /// Registered frames the mosaic-minus-camera offset is averaged over. The camera's error
  /// in the image plane wanders slowly (tens of um over seconds, about 10 um over a gap):
  /// a short average follows it, a long one keeps separate pieces of the mosaic consistent.
  int offset_frames = 2000;
  std::size_t max_poses = 256;  ///< about 10 s of the marker's poses
};

/// Keeps the camera's recent tip poses (T_C^D) and, once the region's origin T_C^I is known,
/// gives the tip's position in mosaic pixels at any recent stamp (a line fitted over time to the
/// poses around it, so latency and the marker's noise neither lag nor shake it). Frames that
/// registration placed teach it the offset between the mosaic and the camera's track (the
/// camera's slowly changing error plus the mosaic's own drift); predict() adds that offset, so
/// a frame placed by it lands where the registered pieces around it put the same tissue.
class GapBridge {
 public:
  explicit GapBridge(const GapBridgeOptions& options = {});

  void add_pose(std::int64_t stamp_ns, const Eigen::Isometry3d& T_camera_tip);
  /// The newest pose within max_age_ns of stamp_ns (the region's origin is taken from it).
  std::optional<Eigen::Isometry3d> pose_near(std::int64_t stamp_ns, std::int64_t max_age_ns) const;

  /// A new region: its origin T_C^I and scale; the learnt offset is dropped, poses kept.
  void start_region(const Eigen::Isometry3d& T_camera_image, double um_per_px);
  void clear_region();  ///< no origin until the next start_region()
  bool has_origin() const { return origin_.has_value(); }

  /// The camera's tip at stamp_ns in mosaic px (origin-relative, no offset); none without an
  /// origin or without poses around the stamp.
  std::optional<cv::Point2d> camera_px(std::int64_t stamp_ns) const;
  /// A frame that registration placed at mosaic_px: updates the offset.
  void observe(std::int64_t stamp_ns, cv::Point2d mosaic_px);
  /// Where the frame at stamp_ns lies by the camera: camera_px() + the offset.
  std::optional<cv::Point2d> predict(std::int64_t stamp_ns) const;
  /// How far stamp_ns lies past the newest pose the fit for it would use (negative when a pose
  /// after the stamp has arrived); none without poses up to fit_after_ns after it.
  std::optional<std::int64_t> pose_lag_ns(std::int64_t stamp_ns) const;

 private:
  struct StampedPose {
    std::int64_t stamp_ns = 0;
    Eigen::Isometry3d T_camera_tip = Eigen::Isometry3d::Identity();
  };
  std::optional<Eigen::Vector3d> tip_at(std::int64_t stamp_ns) const;
  std::optional<std::int64_t> newest_fit_pose_ns(std::int64_t stamp_ns) const;

  GapBridgeOptions options_;
  std::deque<StampedPose> poses_;               ///< oldest first
  std::optional<Eigen::Isometry3d> origin_;     ///< T_C^I
  double um_per_px_ = 1.0;
  cv::Point2d offset_px_;                       ///< mosaic minus camera
  int offset_samples_ = 0;                      ///< capped at offset_frames
};

}  // namespace endoscan::pcle
