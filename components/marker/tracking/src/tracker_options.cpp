// validate_tracker_options() and track_status_name(): the facade's plain-data helpers.
#include "endoscan/marker/marker_tracker.hpp"

#include <sstream>
#include <string>
#include <utility>

namespace endoscan::marker {
namespace {

/// Collects the first violated rule as "field: rule, got value".
class Checker {
 public:
  explicit Checker(std::string prefix) : prefix_(std::move(prefix)) {}
  // Written as "ok" conditions so that NaN (every comparison false) fails them.
  void require(bool ok, const std::string& field, const std::string& rule, double value) {
    if (ok || !error_.empty()) return;
    std::ostringstream out;
    out << prefix_ << field << ": " << rule << ", got " << value;
    error_ = out.str();
  }
  void in_range(double value, double lo, double hi, const std::string& field) {
    std::ostringstream rule;
    rule << "must be in [" << lo << ", " << hi << "]";
    require(value >= lo && value <= hi, field, rule.str(), value);
  }
  void positive(double value, const std::string& field) {
    require(value > 0.0, field, "must be > 0", value);
  }
  const std::string& error() const { return error_; }

 private:
  std::string prefix_;
  std::string error_;
};

std::string check_detector(const DotDetectorOptions& o) {
  Checker c("detector.");
  c.in_range(o.block_size_px, 3, 501, "block_size_px");
  c.in_range(o.threshold_offset_grey, 0, 255, "threshold_offset_grey");
  c.in_range(o.min_area_px, 1, 1e6, "min_area_px");
  c.require(o.max_area_px > o.min_area_px, "max_area_px", "must exceed min_area_px", o.max_area_px);
  c.in_range(o.min_contrast_grey, 0, 255, "min_contrast_grey");
  c.in_range(o.min_contrast_ratio, 0, 1, "min_contrast_ratio");
  c.in_range(o.min_plate_grey, 0, 255, "min_plate_grey");
  c.in_range(o.min_inertia_ratio, 0, 1, "min_inertia_ratio");
  c.in_range(o.min_ellipse_fill, 0, 1, "min_ellipse_fill");
  c.require(o.max_ellipse_fill > o.min_ellipse_fill, "max_ellipse_fill",
            "must exceed min_ellipse_fill", o.max_ellipse_fill);
  c.in_range(o.support_margin_px, 0, 10, "support_margin_px");
  c.in_range(o.max_blobs, 4, 4096, "max_blobs");
  return c.error();
}

std::string check_identifier(const PatternIdentifierOptions& o) {
  Checker c("identifier.");
  c.in_range(o.min_dots, 4, kMaxMarkerDots, "min_dots");
  c.in_range(o.image_neighbours, 2, 16, "image_neighbours");
  c.in_range(o.model_neighbours, 2, 16, "model_neighbours");
  c.require(o.coarse_tolerance > 0.0 && o.coarse_tolerance <= 0.5, "coarse_tolerance",
            "must be in (0, 0.5] (half the spacing would match neighbours)", o.coarse_tolerance);
  c.positive(o.inlier_tolerance_px, "inlier_tolerance_px");
  c.positive(o.max_sigma_px, "max_sigma_px");
  c.require(o.max_size_ratio > 1.0, "max_size_ratio", "must be > 1", o.max_size_ratio);
  c.in_range(o.ambiguity_margin, 1, kMaxMarkerDots, "ambiguity_margin");
  c.require(o.max_tilt_deg > 0.0 && o.max_tilt_deg < 90.0, "max_tilt_deg", "must be in (0, 90)",
            o.max_tilt_deg);
  c.positive(o.min_distance_m, "min_distance_m");
  c.require(o.max_distance_m > o.min_distance_m, "max_distance_m", "must exceed min_distance_m",
            o.max_distance_m);
  c.in_range(o.max_candidates, 1, 1000, "max_candidates");
  return c.error();
}

std::string check_tracker(const DotTrackerOptions& o) {
  Checker c("tracker.");
  c.in_range(o.lk_window_px, 5, 101, "lk_window_px");
  c.in_range(o.lk_pyramid_levels, 0, 6, "lk_pyramid_levels");
  c.positive(o.max_forward_backward_px, "max_forward_backward_px");
  c.in_range(o.crop_margin_px, o.lk_window_px, 10000, "crop_margin_px");
  c.positive(o.max_refine_shift_px, "max_refine_shift_px");
  return c.error();
}

std::string check_pose(const PoseEstimatorOptions& o) {
  Checker c("pose.");
  c.in_range(o.min_dots, 4, kMaxMarkerDots, "min_dots");
  c.positive(o.max_rms_px, "max_rms_px");
  c.positive(o.max_dot_residual_px, "max_dot_residual_px");
  c.in_range(o.max_outliers, 0, kMaxMarkerDots, "max_outliers");
  c.positive(o.residual_floor_px, "residual_floor_px");
  c.in_range(o.flip_min_chi2, 0, 1e6, "flip_min_chi2");
  c.in_range(o.flip_harmless_deg, 0, 45, "flip_harmless_deg");
  c.positive(o.min_distance_m, "min_distance_m");
  c.require(o.max_distance_m > o.min_distance_m, "max_distance_m", "must exceed min_distance_m",
            o.max_distance_m);
  c.require(o.max_tilt_deg > 0.0 && o.max_tilt_deg <= 90.0, "max_tilt_deg", "must be in (0, 90]",
            o.max_tilt_deg);
  c.positive(o.max_jump_m, "max_jump_m");
  c.positive(o.max_jump_deg, "max_jump_deg");
  return c.error();
}

std::string check_stereo(const StereoRefinerOptions& o) {
  Checker c("stereo.");
  c.positive(o.max_shift_px, "max_shift_px");
  c.in_range(o.min_right_dots, 3, kMaxMarkerDots, "min_right_dots");
  c.in_range(o.max_iterations, 1, 1000, "max_iterations");
  c.positive(o.max_rms_px, "max_rms_px");
  c.positive(o.max_dot_residual_px, "max_dot_residual_px");
  c.positive(o.residual_floor_px, "residual_floor_px");
  return c.error();
}

std::string check_top(const TrackerOptions& o) {
  Checker c("");
  c.in_range(o.min_tracked_dots, 4, kMaxMarkerDots, "min_tracked_dots");
  c.in_range(o.max_coast_frames, 0, 1000, "max_coast_frames");
  c.positive(o.recover_shift_px, "recover_shift_px");
  return c.error();
}

}  // namespace

core::Status validate_tracker_options(const TrackerOptions& options) {
  for (const std::string& error :
       {check_detector(options.detector), check_identifier(options.identifier),
        check_tracker(options.tracker), check_pose(options.pose), check_stereo(options.stereo),
        check_top(options)}) {
    if (!error.empty()) return core::Status::error("tracker options: " + error);
  }
  return core::Status::ok();
}

const char* track_status_name(TrackStatus status) {
  switch (status) {
    case TrackStatus::kTracking: return "tracking";
    case TrackStatus::kReacquired: return "reacquired";
    case TrackStatus::kNoMarker: return "no_marker";
    case TrackStatus::kTooFewDots: return "too_few_dots";
    case TrackStatus::kAmbiguous: return "ambiguous";
    case TrackStatus::kHighResidual: return "high_residual";
    case TrackStatus::kJump: return "jump";
    case TrackStatus::kBadImage: return "bad_image";
    case TrackStatus::kNotInitialised: return "not_initialised";
  }
  return "unknown";
}

}  // namespace endoscan::marker
