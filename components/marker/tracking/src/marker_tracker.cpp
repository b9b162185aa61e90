#include "endoscan/marker/marker_tracker.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

namespace endoscan::marker {
namespace {

using Clock = std::chrono::steady_clock;

double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

TrackStatus status_of(PoseCheck check) {
  switch (check) {
    case PoseCheck::kOk: return TrackStatus::kTracking;
    case PoseCheck::kTooFewDots: return TrackStatus::kTooFewDots;
    case PoseCheck::kHighResidual: return TrackStatus::kHighResidual;
    case PoseCheck::kAmbiguous: return TrackStatus::kAmbiguous;
    case PoseCheck::kJump: return TrackStatus::kJump;
  }
  return TrackStatus::kAmbiguous;
}

TrackStatus status_of(IdentifyOutcome outcome) {
  switch (outcome) {
    case IdentifyOutcome::kNoPattern: return TrackStatus::kNoMarker;
    case IdentifyOutcome::kTooFew: return TrackStatus::kTooFewDots;
    case IdentifyOutcome::kAmbiguous: return TrackStatus::kAmbiguous;
    case IdentifyOutcome::kIdentified: return TrackStatus::kReacquired;
  }
  return TrackStatus::kAmbiguous;
}

std::string check_camera(const stereo::CameraCalibration& c, const std::string& side) {
  const std::string where = "calibration." + side + ".";
  if (c.width_px <= 0 || c.height_px <= 0) return where + "image size must be positive";
  const bool finite_k = std::isfinite(c.K(0, 0)) && std::isfinite(c.K(1, 1)) &&
                        std::isfinite(c.K(0, 2)) && std::isfinite(c.K(1, 2));
  if (!finite_k || !(c.K(0, 0) > 0.0) || !(c.K(1, 1) > 0.0)) {
    return where + "K: focal lengths must be finite and positive (is the camera calibrated?)";
  }
  const std::size_t n = c.D.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    return where + "D: OpenCV takes 0, 4, 5, 8, 12 or 14 coefficients, got " + std::to_string(n);
  }
  for (double d : c.D) {
    if (!std::isfinite(d)) return where + "D: coefficients must be finite";
  }
  return {};
}

std::string check_extrinsics(const stereo::StereoCalibration& c) {
  bool finite = true;
  for (int k = 0; k < 9; ++k) finite = finite && std::isfinite(c.R_right_left.val[k]);
  for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(c.T_right_left_m[k]);
  if (!finite) return "calibration.R_right_left/T_right_left_m: must be finite";
  if (!(cv::norm(c.T_right_left_m) > 0.0)) {
    return "calibration.T_right_left_m: zero baseline; stereo needs a calibrated pair";
  }
  return {};
}

}  // namespace

/// The pipeline objects (built by init) and the track between frames.
struct MarkerTracker::Impl {
  Impl(const Marker& marker, const stereo::StereoCalibration& calibration,
       const TrackerOptions& o)
      : options(o),
        calibration(calibration),
        detector(o.detector),
        identifier(marker, calibration.left.K, o.identifier),
        tracker(o.tracker, o.detector),
        pose(marker, calibration.left, o.pose),
        stereo(marker, calibration, o.stereo, o.detector),
        model_count(static_cast<int>(marker.dots().size())) {}

  MarkerObservation track(const cv::Mat& left, const cv::Mat& right);
  bool prepare(const cv::Mat& left, const cv::Mat& right, MarkerObservation* obs);
  bool follow(MarkerObservation* obs, std::vector<TrackedDot>* found);
  void acquire(MarkerObservation* obs);
  Identification identify(std::vector<DotBlob>* blobs);
  PoseResult solve(const std::vector<TrackedDot>& dots, MarkerObservation* obs);
  void recover_missing(PoseResult* result, MarkerObservation* obs);
  void accept(const PoseResult& result, TrackStatus status, MarkerObservation* obs);
  void lose(MarkerObservation* obs);
  int min_tracked() const { return std::max(options.min_tracked_dots, options.pose.min_dots); }
  const Eigen::Isometry3d* previous() const {
    return previous_pose ? &*previous_pose : nullptr;
  }

  TrackerOptions options;
  stereo::StereoCalibration calibration;
  DotDetector detector;
  PatternIdentifier identifier;
  DotTracker tracker;
  PoseEstimator pose;
  StereoRefiner stereo;
  int model_count = 0;

  cv::Mat grey, right_grey, previous_grey;
  std::vector<TrackedDot> dots;  ///< the last good frame's dots (empty: not tracking)
  std::optional<Eigen::Isometry3d> previous_pose;
  int frames_since_good = 1;
  std::string stereo_note;  ///< why the last solve kept the mono pose, if it did
};

MarkerTracker::MarkerTracker() = default;
MarkerTracker::~MarkerTracker() = default;
MarkerTracker::MarkerTracker(MarkerTracker&&) noexcept = default;
MarkerTracker& MarkerTracker::operator=(MarkerTracker&&) noexcept = default;

core::Status MarkerTracker::init(const Marker& marker,
                                 const stereo::StereoCalibration& calibration,
                                 const TrackerOptions& options) {
  impl_.reset();
  if (core::Status status = validate_tracker_options(options); !status) return status;
  for (const std::string& error :
       {check_camera(calibration.left, "left"),
        options.use_stereo ? check_camera(calibration.right, "right") : std::string(),
        options.use_stereo ? check_extrinsics(calibration) : std::string()}) {
    if (!error.empty()) return core::Status::error("marker tracker: " + error);
  }
  impl_ = std::make_unique<Impl>(marker, calibration, options);
  return core::Status::ok();
}

void MarkerTracker::reset() {
  if (!impl_) return;
  impl_->dots.clear();
  impl_->previous_pose.reset();
  impl_->frames_since_good = 1;
}

MarkerObservation MarkerTracker::track(const cv::Mat& left, const cv::Mat& right) {
  if (!impl_) {
    MarkerObservation obs;
    obs.status = TrackStatus::kNotInitialised;
    obs.message = "marker tracker: call init() with a marker and a calibration first";
    return obs;
  }
  return impl_->track(left, right);
}

MarkerObservation MarkerTracker::Impl::track(const cv::Mat& left, const cv::Mat& right) {
  MarkerObservation obs;
  if (!prepare(left, right, &obs)) {
    lose(&obs);
    return obs;
  }
  std::vector<TrackedDot> followed;
  if (!dots.empty() && follow(&obs, &followed)) return obs;
  acquire(&obs);
  // Too few dots to trust tracking alone, but if identification failed they may still do.
  const int usable = static_cast<int>(followed.size());
  if (!obs.pose_valid() && usable >= options.pose.min_dots && usable < min_tracked()) {
    MarkerObservation bridged = obs;
    const PoseResult result = solve(followed, &bridged);
    if (result.ok()) {
      accept(result, TrackStatus::kTracking, &bridged);
      return bridged;
    }
  }
  if (!obs.pose_valid()) lose(&obs);
  return obs;
}

bool MarkerTracker::Impl::prepare(const cv::Mat& left, const cv::Mat& right,
                                  MarkerObservation* obs) {
  const cv::Size size(calibration.left.width_px, calibration.left.height_px);
  core::Status status = DotDetector::to_grey(left, size, &grey);
  if (status && options.use_stereo && !right.empty()) {
    status = DotDetector::to_grey(right, {calibration.right.width_px, calibration.right.height_px},
                                  &right_grey);
    if (!status) status = core::Status::error("right " + status.message());
  } else if (status) {
    right_grey.release();
  } else {
    status = core::Status::error("left " + status.message());
  }
  if (status) return true;
  obs->status = TrackStatus::kBadImage;
  obs->message = status.message();
  return false;
}

bool MarkerTracker::Impl::follow(MarkerObservation* obs, std::vector<TrackedDot>* found) {
  double flow_ms = 0.0, refine_ms = 0.0;
  *found = tracker.track(previous_grey, grey, dots, &flow_ms, &refine_ms);
  obs->track_ms = flow_ms;
  obs->detect_ms = refine_ms;
  if (static_cast<int>(found->size()) < min_tracked()) return false;
  const PoseResult result = solve(*found, obs);
  if (!result.ok()) return false;
  accept(result, TrackStatus::kTracking, obs);
  return true;
}

void MarkerTracker::Impl::acquire(MarkerObservation* obs) {
  const auto start = Clock::now();
  std::vector<DotBlob> blobs;
  const Identification id = identify(&blobs);
  obs->detect_ms += elapsed_ms(start);
  if (!id.identified()) {
    obs->status = blobs.empty() ? TrackStatus::kNoMarker : status_of(id.outcome);
    obs->message = blobs.empty() ? "no dark dots on a bright plate in view" : id.message;
    return;
  }
  std::vector<TrackedDot> found;
  for (std::size_t i = 0; i < id.model_index.size(); ++i) {
    const DotBlob& b = blobs[id.point_index[i]];
    found.push_back({id.model_index[i], cv::Point2f(static_cast<float>(b.centre_px.x),
                                                    static_cast<float>(b.centre_px.y)),
                     b.major_diameter_px});
  }
  const PoseResult result = solve(found, obs);
  if (result.ok()) {
    accept(result, TrackStatus::kReacquired, obs);
    return;
  }
  obs->status = status_of(result.check);
  obs->message = result.message;
}

Identification MarkerTracker::Impl::identify(std::vector<DotBlob>* blobs) {
  (void)detector.detect(grey, blobs);  // grey is mono8 of the right size: cannot fail
  std::vector<cv::Point2d> centres, ideal;
  std::vector<double> ink;
  for (const DotBlob& b : *blobs) {
    centres.push_back(b.centre_px);
    ink.push_back(b.ink_area_px);
  }
  // The identifier works where the plate maps by a homography: undistorted pixels.
  if (!centres.empty()) {
    cv::undistortPoints(centres, ideal, calibration.left.K, calibration.left.D, cv::noArray(),
                        calibration.left.K);
  }
  return identifier.identify(ideal, ink);
}

PoseResult MarkerTracker::Impl::solve(const std::vector<TrackedDot>& found,
                                      MarkerObservation* obs) {
  const auto start = Clock::now();
  std::vector<int> index;
  std::vector<cv::Point2f> pixels;
  for (const TrackedDot& d : found) {
    index.push_back(d.model_index);
    pixels.push_back(d.pixel);
  }
  PoseResult result = pose.estimate(index, pixels, previous(), frames_since_good);
  if (result.ok()) recover_missing(&result, obs);
  stereo_note.clear();
  if (result.ok() && options.use_stereo) {
    if (right_grey.empty()) {
      stereo_note = "no right image: mono pose";
    } else {
      obs->dots_right = stereo.refine(right_grey, &result.estimate, &stereo_note);
      obs->used_stereo = obs->dots_right > 0;
    }
  }
  obs->pnp_ms += elapsed_ms(start);
  return result;
}

void MarkerTracker::Impl::recover_missing(PoseResult* result, MarkerObservation* obs) {
  const auto start = Clock::now();
  const PoseEstimate& e = result->estimate;
  std::vector<int> missing;
  for (int j = 0; j < model_count; ++j) {
    if (std::find(e.model_index.begin(), e.model_index.end(), j) == e.model_index.end()) {
      missing.push_back(j);
    }
  }
  std::vector<double> diameters;
  const std::vector<cv::Point2f> at = pose.project(e.rvec, e.tvec, missing, &diameters);
  std::vector<TrackedDot> predicted;
  for (std::size_t k = 0; k < missing.size(); ++k) predicted.push_back({missing[k], at[k], diameters[k]});
  const std::vector<TrackedDot> found = tracker.refine(grey, predicted, options.recover_shift_px);
  obs->detect_ms += elapsed_ms(start);
  if (found.empty()) return;
  std::vector<int> index = e.model_index;
  std::vector<cv::Point2f> pixels = e.pixels;
  for (const TrackedDot& d : found) {
    index.push_back(d.model_index);
    pixels.push_back(d.pixel);
  }
  PoseResult more = pose.estimate(index, pixels, previous(), frames_since_good);
  if (more.ok() && more.estimate.dots_used > e.dots_used) *result = std::move(more);
}

void MarkerTracker::Impl::accept(const PoseResult& result, TrackStatus status,
                                 MarkerObservation* obs) {
  const PoseEstimate& e = result.estimate;
  obs->status = status;
  obs->message = std::string(status == TrackStatus::kTracking ? "tracking " : "reacquired ") +
                 std::to_string(e.dots_used) + " dots" +
                 (obs->used_stereo ? " + " + std::to_string(obs->dots_right) + " right" : "") +
                 (stereo_note.empty() ? "" : "; " + stereo_note);
  obs->T_camera_marker = e.T_camera_marker;
  obs->covariance = e.covariance;
  obs->dots_used = e.dots_used;
  obs->reprojection_rms_px = e.rms_px;
  obs->model_index = e.model_index;
  obs->pixels_left = e.pixels;
  std::vector<double> diameters;
  (void)pose.project(e.rvec, e.tvec, e.model_index, &diameters);
  dots.clear();
  for (std::size_t i = 0; i < e.model_index.size(); ++i) {
    dots.push_back({e.model_index[i], e.pixels[i], diameters[i]});
  }
  grey.copyTo(previous_grey);
  previous_pose = e.T_camera_marker;
  frames_since_good = 1;
}

void MarkerTracker::Impl::lose(MarkerObservation* obs) {
  if (obs->status == TrackStatus::kJump) {
    // The jump may be real (a fast move): forget the old pose so the next frame can start over.
    dots.clear();
    previous_pose.reset();
  }
  ++frames_since_good;
  if (frames_since_good > options.max_coast_frames + 1) {
    dots.clear();
    previous_pose.reset();
  }
}

}  // namespace endoscan::marker
