// MarkerTracker on simulated laparoscope images: accuracy against the renderer's truth,
// occlusion by the shaft, motion blur, highlights, bad input, a motion sequence with a lost
// frame, and stereo against mono.
#include "endoscan/marker/marker_tracker.hpp"
#include "endoscan/sim/stereo_renderer.hpp"
#include "sim_calibration.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace endoscan::marker {
namespace {

using sim::Pose;
using sim::Vec3;

const char* const kMarkerPath = ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml";
constexpr double kDeg = M_PI / 180.0;

/// Tissue 105 mm ahead (behind every marker pose used here), tilted 20 degrees, larger than
/// the default patch so that it fills the background around the marker.
Pose tissue_pose() {
  Pose pose = Pose::Identity();
  pose.linear() = (Eigen::AngleAxisd(20.0 * kDeg, Vec3::UnitX()) *
                   Eigen::AngleAxisd(M_PI, Vec3::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Vec3(0.0, 0.0, 0.105);
  return pose;
}

sim::SurfaceConfig wide_surface() {
  sim::SurfaceConfig config;
  config.size_x = 0.080;
  config.size_y = 0.065;
  return config;
}

/// Texels of 0.08 mm: still finer than a pixel's footprint on tissue 105 mm away.
sim::MacroTextureConfig wide_texture() {
  sim::MacroTextureConfig config;
  config.extent_x_m = 0.082;
  config.extent_y_m = 0.067;
  config.texel_m = 8e-5;
  return config;
}

/// One scene for the whole binary: renderers cost about 0.3 s each. Both render with every
/// effect on (wet-tissue and metal highlights, vignetting, optics blur, noise, distortion).
struct Scene {
  Marker marker = Marker::load(kMarkerPath);
  sim::StereoCamera camera = sim::make_stereo_camera();
  sim::Surface surface{wide_surface(), tissue_pose()};
  sim::MacroTexture texture{wide_texture()};
  stereo::StereoCalibration calibration = sim::exact_calibration(camera);
  std::unique_ptr<sim::StereoRenderer> plain;    ///< the shaft coaxial with the probe
  std::unique_ptr<sim::StereoRenderer> pitched;  ///< the shaft swung in front of the plate

  Scene() {
    sim::InstrumentConfig pitched_config;
    pitched_config.shaft_pitch_rad = 0.6;
    plain = std::make_unique<sim::StereoRenderer>(sim::StereoRendererConfig{}, camera, surface,
                                                  texture, sim::Instrument({}, marker));
    pitched = std::make_unique<sim::StereoRenderer>(sim::StereoRendererConfig{}, camera, surface,
                                                    texture,
                                                    sim::Instrument(pitched_config, marker));
  }
};

Scene& scene() {
  static Scene instance;
  return instance;
}

/// T_camera_marker with the marker centre at `centre`, upright and facing the camera, then
/// turned about the camera's x axis by `elevation` and its y axis by `azimuth`.
Pose marker_pose(const Vec3& centre, double elevation_rad, double azimuth_rad = 0.0) {
  Eigen::Matrix3d upright;
  upright.col(0) = Vec3::UnitX();
  upright.col(1) = -Vec3::UnitY();
  upright.col(2) = -Vec3::UnitZ();
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(elevation_rad, Vec3::UnitX()) *
               Eigen::AngleAxisd(azimuth_rad, Vec3::UnitY()) * upright;
  T.translation() = centre;
  return T;
}

sim::StereoFrame render(sim::StereoRenderer& renderer, const Pose& T_camera_marker) {
  return renderer.render(T_camera_marker * renderer.instrument().T_M_D());
}

struct PoseError {
  double translation_mm = 0.0;
  double rotation_deg = 0.0;
};

PoseError error_of(const Eigen::Isometry3d& estimate, const Pose& truth) {
  return {(estimate.translation() - truth.translation()).norm() * 1e3,
          Eigen::AngleAxisd(estimate.linear().transpose() * truth.linear()).angle() / kDeg};
}

MarkerTracker make_tracker(const TrackerOptions& options = {}) {
  MarkerTracker tracker;
  const core::Status status = tracker.init(scene().marker, scene().calibration, options);
  EXPECT_TRUE(status) << status.message();
  return tracker;
}

/// The marker plate region between x_from and x_to (marker frame, metres) painted over in
/// the left image, as an occluding instrument would.
void paint_over_plate(sim::StereoFrame* frame, const Pose& T_camera_marker, double x_from_m,
                      double x_to_m) {
  const double half_h = 0.5 * scene().marker.plate_height_m() + 5e-4;
  std::vector<cv::Point> polygon;
  for (const auto& [x, y] : {std::pair{x_from_m, -half_h}, std::pair{x_to_m, -half_h},
                             std::pair{x_to_m, half_h}, std::pair{x_from_m, half_h}}) {
    const auto pixel = scene().camera.left.project(T_camera_marker * Vec3(x, y, 0.0));
    polygon.emplace_back(static_cast<int>(pixel->x()), static_cast<int>(pixel->y()));
  }
  cv::fillConvexPoly(frame->left_bgr, polygon, cv::Scalar(35, 30, 40), cv::LINE_AA);
}

constexpr double kPlateHalfWidthM = 0.0055;  // a little beyond the 10 mm plate

// ---------------------------------------------------------------------------------------------

/// Still poses over the working range (55-90 mm, face turned up to ~50 degrees).
struct StillPose {
  Pose truth;
  sim::StereoFrame frame;
};

const std::vector<StillPose>& still_poses() {
  static const std::vector<StillPose> poses = [] {
    std::vector<StillPose> out;
    for (double z : {0.055, 0.07, 0.09}) {
      for (double elevation : {0.0, 0.3, 0.6, 0.85}) {
        for (double azimuth : {-0.4, 0.0, 0.4}) {
          const Pose truth = marker_pose(Vec3(0.003, -0.002, z), elevation, azimuth);
          out.push_back({truth, render(*scene().plain, truth)});
        }
      }
    }
    return out;
  }();
  return poses;
}

struct Accuracy {
  double mean_mm = 0.0, mean_deg = 0.0, worst_mm = 0.0, worst_deg = 0.0;
  double mean_ms = 0.0;
  int valid = 0;
};

Accuracy measure_still(bool use_stereo) {
  TrackerOptions options;
  options.use_stereo = use_stereo;
  Accuracy a;
  for (const StillPose& still : still_poses()) {
    MarkerTracker tracker = make_tracker(options);
    const MarkerObservation obs = tracker.track(still.frame.left_bgr, still.frame.right_bgr);
    EXPECT_EQ(obs.status, TrackStatus::kReacquired) << obs.message;
    EXPECT_EQ(obs.used_stereo, use_stereo);
    if (!obs.pose_valid()) continue;
    const PoseError e = error_of(obs.T_camera_marker, still.truth);
    a.mean_mm += e.translation_mm;
    a.mean_deg += e.rotation_deg;
    a.worst_mm = std::max(a.worst_mm, e.translation_mm);
    a.worst_deg = std::max(a.worst_deg, e.rotation_deg);
    a.mean_ms += obs.detect_ms + obs.pnp_ms;
    ++a.valid;
  }
  if (a.valid > 0) {
    a.mean_mm /= a.valid;
    a.mean_deg /= a.valid;
    a.mean_ms /= a.valid;
  }
  return a;
}

TEST(TrackerRenders, StillPosesAreAccurate) {
  const Accuracy mono = measure_still(false);
  EXPECT_EQ(mono.valid, static_cast<int>(still_poses().size()));
  // Measured on these renders: mean 0.013 mm / 0.04 deg, worst 0.04 mm / 0.2 deg. A dot
  // misplaced by a pixel moves the pose by ~0.1 mm / 0.5 deg; the bounds catch that.
  EXPECT_LT(mono.mean_mm, 0.1);
  EXPECT_LT(mono.mean_deg, 0.2);
  EXPECT_LT(mono.worst_mm, 0.25);
  EXPECT_LT(mono.worst_deg, 0.6);
}

TEST(TrackerRenders, CorrespondencesAndCovarianceMatchTheTruth) {
  MarkerTracker tracker = make_tracker();
  double worst_px = 0.0;
  for (const StillPose& still : still_poses()) {
    tracker.reset();
    const MarkerObservation obs = tracker.track(still.frame.left_bgr, cv::Mat());
    ASSERT_TRUE(obs.pose_valid()) << obs.message;
    ASSERT_EQ(obs.model_index.size(), obs.pixels_left.size());
    EXPECT_GE(obs.dots_used, 10);
    for (std::size_t i = 0; i < obs.model_index.size(); ++i) {
      const Eigen::Vector2d truth = still.frame.left_dots[obs.model_index[i]].pixel;
      worst_px = std::max(worst_px, std::hypot(obs.pixels_left[i].x - truth.x(),
                                               obs.pixels_left[i].y - truth.y()));
    }
    // A valid covariance, and the error within it (the 0.1 px floor makes it cautious).
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(obs.covariance);
    EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0);
    const Vec3 dt = obs.T_camera_marker.translation() - still.truth.translation();
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(std::abs(dt[k]), 5.0 * std::sqrt(obs.covariance(k, k)) + 1e-6) << "axis " << k;
    }
    // Depth is the least certain translation of a face-on plate: ROS order puts it at 2.
    if (still.truth.linear()(2, 2) < -0.99) {
      EXPECT_GT(obs.covariance(2, 2), obs.covariance(0, 0));
    }
  }
  EXPECT_LT(worst_px, 0.3) << "worst dot centre vs the renderer's truth";
}

TEST(TrackerRenders, StereoVersusMono) {
  const Accuracy mono = measure_still(false);
  const Accuracy stereo = measure_still(true);
  EXPECT_EQ(stereo.valid, mono.valid);
  EXPECT_LT(stereo.mean_mm, 0.1);
  EXPECT_LT(stereo.mean_deg, 0.2);
  std::printf("still renders (%d): mono %.4f mm %.4f deg (worst %.3f mm %.3f deg, %.2f ms); "
              "stereo %.4f mm %.4f deg (worst %.3f mm %.3f deg, %.2f ms)\n",
              mono.valid, mono.mean_mm, mono.mean_deg, mono.worst_mm, mono.worst_deg,
              mono.mean_ms, stereo.mean_mm, stereo.mean_deg, stereo.worst_mm, stereo.worst_deg,
              stereo.mean_ms);
  RecordProperty("mono_mean_mm", std::to_string(mono.mean_mm));
  RecordProperty("mono_mean_deg", std::to_string(mono.mean_deg));
  RecordProperty("stereo_mean_mm", std::to_string(stereo.mean_mm));
  RecordProperty("stereo_mean_deg", std::to_string(stereo.mean_deg));
  // The refinement must use the right image, not silently keep the mono pose.
  MarkerTracker tracker = make_tracker([] {
    TrackerOptions o;
    o.use_stereo = true;
    return o;
  }());
  const StillPose& still = still_poses()[5];
  const MarkerObservation obs = tracker.track(still.frame.left_bgr, still.frame.right_bgr);
  EXPECT_TRUE(obs.used_stereo) << obs.message;
  EXPECT_GE(obs.dots_right, 9);
  // Stereo without a right image falls back to mono.
  tracker.reset();
  EXPECT_FALSE(tracker.track(still.frame.left_bgr, cv::Mat()).used_stereo);
}

TEST(TrackerRenders, ShaftOcclusionGivesACorrectPoseOrNone) {
  int valid = 0, partial = 0;
  for (double elevation : {0.8, 0.9, 1.0, 1.1}) {
    for (double azimuth : {-0.4, 0.0, 0.4}) {
      const Pose truth = marker_pose(Vec3(0.0, 0.004, 0.055), elevation, azimuth);
      const sim::StereoFrame frame = render(*scene().pitched, truth);
      MarkerTracker tracker = make_tracker();
      const MarkerObservation obs = tracker.track(frame.left_bgr, cv::Mat());
      if (!obs.pose_valid()) continue;
      ++valid;
      partial += obs.dots_used < 11 ? 1 : 0;
      const PoseError e = error_of(obs.T_camera_marker, truth);
      EXPECT_LT(e.translation_mm, 0.3) << elevation << " " << azimuth;
      EXPECT_LT(e.rotation_deg, 1.0) << elevation << " " << azimuth;
    }
  }
  EXPECT_GE(valid, 6);
  EXPECT_GE(partial, 2) << "the shaft hid no dot: the test proves nothing";
}

/// Halfway between two poses (translation and rotation): what a blurred frame shows.
Pose midway(const Pose& a, const Pose& b) {
  Pose m = Pose::Identity();
  m.translation() = 0.5 * (a.translation() + b.translation());
  m.linear() = Eigen::Quaterniond(a.linear()).slerp(0.5, Eigen::Quaterniond(b.linear()))
                   .toRotationMatrix();
  return m;
}

TEST(TrackerRenders, MotionBlurShowsTheMidExposurePoseOrNone) {
  const Pose closing = marker_pose(Vec3(0.002, 0.0, 0.065), 0.3, 0.2);
  for (double sweep_mm : {0.3, 1.0, 3.0, 6.0}) {
    Pose opening = closing;
    opening.translation().x() -= sweep_mm * 1e-3;
    opening.linear() = Eigen::AngleAxisd(2.0 * sweep_mm * kDeg, Vec3::UnitY()) * opening.linear();
    const sim::StereoFrame frame =
        scene().plain->render(closing * scene().plain->instrument().T_M_D(),
                              opening * scene().plain->instrument().T_M_D());
    MarkerTracker tracker = make_tracker();
    const MarkerObservation obs = tracker.track(frame.left_bgr, cv::Mat());
    if (sweep_mm <= 1.0) {
      ASSERT_TRUE(obs.pose_valid()) << sweep_mm << " mm: " << obs.message;
    }
    if (!obs.pose_valid()) continue;
    // The smear's centroid is mid-sweep: the pose is the mid-exposure one.
    const PoseError e = error_of(obs.T_camera_marker, midway(closing, opening));
    EXPECT_LT(e.translation_mm, 0.25) << sweep_mm << " mm sweep";
    EXPECT_LT(e.rotation_deg, 1.0) << sweep_mm << " mm sweep";
  }
}

TEST(TrackerRenders, HighlightsOnThePlateDoNotBreakTheDots) {
  const Pose truth = marker_pose(Vec3(-0.002, 0.001, 0.06), 0.35, -0.25);
  sim::StereoFrame frame = render(*scene().plain, truth);
  const double px_per_m = 835.0 / truth.translation().z();
  // Saturated glints in the white between dots, one of them across the plate's edge.
  for (const auto& [x, y] : {std::pair{-1.0e-3, 1.0e-3}, std::pair{2.0e-3, 1.0e-3},
                             std::pair{0.5e-3, -1.0e-3}, std::pair{-2.2e-3, -1.5e-3},
                             std::pair{4.9e-3, 1.2e-3}}) {
    const auto centre = scene().camera.left.project(truth * Vec3(x, y, 0.0));
    cv::Mat glint(frame.left_bgr.size(), CV_32F, cv::Scalar(0));
    cv::circle(glint, cv::Point(static_cast<int>(centre->x()), static_cast<int>(centre->y())),
               static_cast<int>(0.3e-3 * px_per_m), cv::Scalar(200), cv::FILLED, cv::LINE_AA);
    cv::GaussianBlur(glint, glint, cv::Size(0, 0), 0.15e-3 * px_per_m);
    cv::Mat glint_bgr;
    cv::cvtColor(glint, glint_bgr, cv::COLOR_GRAY2BGR);
    cv::Mat image;
    frame.left_bgr.convertTo(image, CV_32FC3);
    cv::Mat(image + glint_bgr).convertTo(frame.left_bgr, CV_8UC3);
  }
  MarkerTracker tracker = make_tracker();
  const MarkerObservation obs = tracker.track(frame.left_bgr, cv::Mat());
  ASSERT_TRUE(obs.pose_valid()) << obs.message;
  EXPECT_EQ(obs.dots_used, 11);
  const PoseError e = error_of(obs.T_camera_marker, truth);
  EXPECT_LT(e.translation_mm, 0.1);
  EXPECT_LT(e.rotation_deg, 0.3);
}

TEST(TrackerRenders, BadInputGivesAStatusAndTrackingResumes) {
  MarkerTracker idle;
  EXPECT_EQ(idle.track(cv::Mat(576, 720, CV_8UC3), cv::Mat()).status,
            TrackStatus::kNotInitialised);

  MarkerTracker tracker = make_tracker();
  const sim::StereoFrame tissue = scene().plain->render_tissue_only();
  MarkerObservation obs = tracker.track(tissue.left_bgr, cv::Mat());
  EXPECT_EQ(obs.status, TrackStatus::kNoMarker) << obs.message;
  EXPECT_FALSE(obs.pose_valid());
  EXPECT_FALSE(obs.message.empty());

  cv::Mat grey16, grey32;
  cv::cvtColor(tissue.left_bgr, grey16, cv::COLOR_BGR2GRAY);
  grey16.convertTo(grey32, CV_32F);
  grey16.convertTo(grey16, CV_16U, 256.0);
  for (const cv::Mat& bad : {grey16, grey32, cv::Mat(tissue.left_bgr, cv::Rect(0, 0, 640, 480)),
                             cv::Mat()}) {
    obs = tracker.track(bad, cv::Mat());
    EXPECT_EQ(obs.status, TrackStatus::kBadImage);
    EXPECT_NE(obs.message.find("expected"), std::string::npos) << obs.message;
  }

  const Pose truth = marker_pose(Vec3(0.0, 0.0, 0.065), 0.3, 0.1);
  sim::StereoFrame half = render(*scene().plain, truth);
  paint_over_plate(&half, truth, -kPlateHalfWidthM, 0.0);
  obs = tracker.track(half.left_bgr, cv::Mat());
  if (obs.pose_valid()) {
    const PoseError e = error_of(obs.T_camera_marker, truth);
    EXPECT_LT(e.translation_mm, 0.3) << obs.message;
    EXPECT_LT(e.rotation_deg, 1.0) << obs.message;
  }
  const sim::StereoFrame good = render(*scene().plain, truth);
  obs = tracker.track(good.left_bgr, cv::Mat());
  ASSERT_TRUE(obs.pose_valid()) << obs.message;
  EXPECT_LT(error_of(obs.T_camera_marker, truth).translation_mm, 0.1);
}

TEST(TrackerRenders, OptionsAndCalibrationAreValidated) {
  TrackerOptions options;
  options.pose.max_rms_px = -1.0;
  core::Status status = validate_tracker_options(options);
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("pose.max_rms_px"), std::string::npos) << status.message();
  options = {};
  options.detector.min_contrast_ratio = std::nan("");
  status = validate_tracker_options(options);
  EXPECT_NE(status.message().find("detector.min_contrast_ratio"), std::string::npos);
  EXPECT_TRUE(validate_tracker_options(TrackerOptions{}));

  MarkerTracker tracker;
  stereo::StereoCalibration uncalibrated = scene().calibration;
  uncalibrated.left.K = cv::Matx33d::zeros();
  status = tracker.init(scene().marker, uncalibrated, TrackerOptions{});
  EXPECT_NE(status.message().find("calibration.left.K"), std::string::npos) << status.message();
  EXPECT_EQ(tracker.track(still_poses()[0].frame.left_bgr, cv::Mat()).status,
            TrackStatus::kNotInitialised);
  EXPECT_STREQ(track_status_name(TrackStatus::kHighResidual), "high_residual");
  EXPECT_STREQ(track_status_name(TrackStatus::kReacquired), "reacquired");
}

// ---------------------------------------------------------------------------------------------

/// A dozen frames of the probe moving ~1.5 mm and ~3 degrees a frame.
Pose sequence_pose(int frame) {
  return marker_pose(Vec3(-0.008 + 0.0012 * frame, -0.003 + 0.0005 * frame, 0.07 - 0.0008 * frame),
                     0.2 + 2.0 * kDeg * frame, -0.3 + 2.5 * kDeg * frame);
}

TEST(TrackerRenders, MotionSequenceIsTrackedAcrossLostFrames) {
  // Acquisition only from a fully visible marker: whatever pose a partly hidden frame gets
  // comes from tracking.
  TrackerOptions options;
  options.identifier.min_dots = 11;
  MarkerTracker tracker = make_tracker(options);
  constexpr int kHidden = 5, kPartial = 8;
  sim::StereoFrame partial_frame;
  for (int k = 0; k < 12; ++k) {
    const Pose truth = sequence_pose(k);
    sim::StereoFrame frame = render(*scene().plain, truth);
    if (k == kHidden) paint_over_plate(&frame, truth, -kPlateHalfWidthM, kPlateHalfWidthM);
    if (k == kPartial) {
      paint_over_plate(&frame, truth, -kPlateHalfWidthM, -2.0e-3);  // hides dots 0, 4 and 7
      partial_frame = frame;
    }
    const MarkerObservation obs = tracker.track(frame.left_bgr, cv::Mat());
    if (k == kHidden) {
      EXPECT_FALSE(obs.pose_valid()) << "frame " << k << ": " << obs.message;
      continue;
    }
    const TrackStatus expected = k == 0 ? TrackStatus::kReacquired : TrackStatus::kTracking;
    ASSERT_EQ(obs.status, expected) << "frame " << k << ": " << obs.message;
    const PoseError e = error_of(obs.T_camera_marker, truth);
    EXPECT_LT(e.translation_mm, 0.15) << "frame " << k;
    EXPECT_LT(e.rotation_deg, 0.5) << "frame " << k;
    if (k == kPartial) {
      EXPECT_EQ(obs.dots_used, 8);
    }
    if (k > 0) {
      EXPECT_GT(obs.track_ms, 0.0);
    }
  }
  // From scratch the partly hidden frame cannot be identified with these options.
  MarkerTracker fresh = make_tracker(options);
  EXPECT_FALSE(fresh.track(partial_frame.left_bgr, cv::Mat()).pose_valid());
}

TEST(TrackerRenders, TrackingResumesWhenTheMarkerReturns) {
  MarkerTracker tracker = make_tracker();
  const sim::StereoFrame tissue = scene().plain->render_tissue_only();
  ASSERT_TRUE(tracker.track(render(*scene().plain, sequence_pose(0)).left_bgr, cv::Mat())
                  .pose_valid());
  for (int k = 0; k < 10; ++k) {  // longer than the coasting allows
    EXPECT_EQ(tracker.track(tissue.left_bgr, cv::Mat()).status, TrackStatus::kNoMarker);
  }
  const Pose truth = sequence_pose(6);
  MarkerObservation obs = tracker.track(render(*scene().plain, truth).left_bgr, cv::Mat());
  EXPECT_EQ(obs.status, TrackStatus::kReacquired) << obs.message;
  EXPECT_LT(error_of(obs.T_camera_marker, truth).translation_mm, 0.1);
  obs = tracker.track(render(*scene().plain, sequence_pose(7)).left_bgr, cv::Mat());
  EXPECT_EQ(obs.status, TrackStatus::kTracking) << obs.message;
}

}  // namespace
}  // namespace endoscan::marker
