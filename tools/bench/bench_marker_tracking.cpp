// Cost of the marker tracker per 720x576 frame on one core (OpenCV pinned to one thread), on
// frames the simulator renders once in the set-up (probe 60-75 mm away, swaying a little
// each frame, tissue behind it):
// - FirstFrame: full-frame dot detection + pattern identification + PnP (acquisition);
// - TrackingFrame: Lucas-Kanade + windowed re-detection + PnP, frame after frame;
// - TrackingFrameStereo: the same with the right image's dots in the refinement;
// - StereoRefinement: the stereo step alone (the extra stereo costs);
// - SimpleBlobDetectorFirstFrame: the obvious alternative, cv::SimpleBlobDetector on the full
//   frame + the same identification + PnP;
// - Detect / SimpleBlobDetector: the two detectors alone.
// The set-up also prints the accuracy of mono, stereo and the SimpleBlobDetector pipeline
// against the renderer's truth.
//
//   endoscan_bench_marker_tracking --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "endoscan/marker/marker_tracker.hpp"
#include "endoscan/sim/stereo_renderer.hpp"
#include "sim_calibration.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#ifndef ENDOSCAN_SOURCE_DIR
#define ENDOSCAN_SOURCE_DIR "."  // run from the source tree when the build does not say
#endif

namespace {
using namespace endoscan;
using sim::Pose;
using sim::Vec3;

constexpr int kFrames = 24;

Pose tissue_pose() {
  Pose pose = Pose::Identity();
  pose.linear() = (Eigen::AngleAxisd(0.35, Vec3::UnitX()) * Eigen::AngleAxisd(M_PI, Vec3::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Vec3(0.0, 0.0, 0.105);
  return pose;
}

/// The marker swaying: ~0.8 mm and ~1.5 degrees a frame, 60-75 mm from the camera.
Pose marker_pose(int frame) {
  const double phase = 0.25 * frame;
  Eigen::Matrix3d upright;
  upright.col(0) = Vec3::UnitX();
  upright.col(1) = -Vec3::UnitY();
  upright.col(2) = -Vec3::UnitZ();
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.35 + 0.1 * std::sin(phase), Vec3::UnitX()) *
               Eigen::AngleAxisd(0.2 * std::cos(phase), Vec3::UnitY()) * upright;
  T.translation() = Vec3(0.004 * std::sin(phase), -0.002, 0.0675 + 0.0075 * std::cos(phase));
  return T;
}

/// Everything rendered once: a back-and-forth sequence, so consecutive frames stay close.
struct Fixture {
  marker::Marker marker = marker::Marker::load(ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml");
  sim::StereoCamera camera = sim::make_stereo_camera();
  stereo::StereoCalibration calibration = sim::exact_calibration(camera);
  std::vector<sim::StereoFrame> frames;
  std::vector<Pose> truth;

  Fixture() {
    sim::SurfaceConfig surface_config;
    surface_config.size_x = 0.080;
    surface_config.size_y = 0.065;
    sim::MacroTextureConfig texture_config;
    texture_config.extent_x_m = 0.082;
    texture_config.extent_y_m = 0.067;
    texture_config.texel_m = 8e-5;
    sim::StereoRenderer renderer(sim::StereoRendererConfig{}, camera,
                                 sim::Surface(surface_config, tissue_pose()),
                                 sim::MacroTexture(texture_config), sim::Instrument({}, marker));
    for (int k = 0; k < kFrames; ++k) {
      truth.push_back(marker_pose(k));
      frames.push_back(renderer.render(truth.back() * renderer.instrument().T_M_D()));
    }
  }
  /// Frame index of step `i` of the ping-pong sequence 0..N-1, N-2..1, 0, ...
  static int step(long i) {
    const int period = 2 * kFrames - 2;
    const int k = static_cast<int>(i % period);
    return k < kFrames ? k : period - k;
  }
};

const Fixture& fixture() {
  static const Fixture instance;
  return instance;
}

marker::MarkerTracker make_tracker(bool use_stereo) {
  marker::TrackerOptions options;
  options.use_stereo = use_stereo;
  marker::MarkerTracker tracker;
  if (!tracker.init(fixture().marker, fixture().calibration, options)) std::abort();
  return tracker;
}

void BM_FirstFrame(benchmark::State& state) {
  marker::MarkerTracker tracker = make_tracker(false);
  long i = 0, valid = 0;
  while (state.KeepRunning()) {
    tracker.reset();
    const marker::MarkerObservation obs = tracker.track(fixture().frames[Fixture::step(i++)].left_bgr, cv::Mat());
    valid += obs.pose_valid() ? 1 : 0;
  }
  state.counters["valid"] = benchmark::Counter(static_cast<double>(valid) / static_cast<double>(i));
}
BENCHMARK(BM_FirstFrame)->Unit(benchmark::kMillisecond);

void tracking(benchmark::State& state, bool use_stereo) {
  marker::MarkerTracker tracker = make_tracker(use_stereo);
  long i = 0, tracked = 0;
  const auto& frames = fixture().frames;
  (void)tracker.track(frames[0].left_bgr, frames[0].right_bgr);
  while (state.KeepRunning()) {
    const sim::StereoFrame& frame = frames[Fixture::step(++i)];
    const marker::MarkerObservation obs = tracker.track(frame.left_bgr, frame.right_bgr);
    tracked += obs.status == marker::TrackStatus::kTracking ? 1 : 0;
  }
  state.counters["tracking"] =
      benchmark::Counter(static_cast<double>(tracked) / static_cast<double>(i));
}
void BM_TrackingFrame(benchmark::State& state) { tracking(state, false); }
void BM_TrackingFrameStereo(benchmark::State& state) { tracking(state, true); }
BENCHMARK(BM_TrackingFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackingFrameStereo)->Unit(benchmark::kMillisecond);

void BM_StereoRefinement(benchmark::State& state) {
  const Fixture& f = fixture();
  marker::MarkerTracker tracker = make_tracker(false);
  const marker::MarkerObservation obs = tracker.track(f.frames[0].left_bgr, cv::Mat());
  const marker::PoseEstimator pose(f.marker, f.calibration.left);
  const marker::PoseResult mono = pose.estimate(obs.model_index, obs.pixels_left, nullptr);
  marker::StereoRefiner refiner(f.marker, f.calibration, {}, {});
  cv::Mat right_grey;
  cv::cvtColor(f.frames[0].right_bgr, right_grey, cv::COLOR_BGR2GRAY);
  std::string why;
  while (state.KeepRunning()) {
    marker::PoseEstimate estimate = mono.estimate;
    benchmark::DoNotOptimize(refiner.refine(right_grey, &estimate, &why));
  }
}
BENCHMARK(BM_StereoRefinement)->Unit(benchmark::kMillisecond);

cv::Ptr<cv::SimpleBlobDetector> simple_blob_detector() {
  cv::SimpleBlobDetector::Params p;
  p.filterByColor = true;
  p.blobColor = 0;  // dark blobs
  p.minThreshold = 30;
  p.maxThreshold = 200;
  p.thresholdStep = 10;
  p.filterByArea = true;
  p.minArea = 10;
  p.maxArea = 3000;
  p.filterByCircularity = true;
  p.minCircularity = 0.6F;
  p.filterByInertia = true;
  p.minInertiaRatio = 0.2F;
  p.filterByConvexity = true;
  p.minConvexity = 0.85F;
  return cv::SimpleBlobDetector::create(p);
}

/// SimpleBlobDetector + identification + PnP, as the tracker's acquisition does it.
marker::PoseResult simple_blob_pipeline(const cv::Mat& bgr, cv::SimpleBlobDetector& detector,
                                        const marker::PatternIdentifier& identifier,
                                        const marker::PoseEstimator& pose) {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::KeyPoint> keypoints;
  detector.detect(grey, keypoints);
  std::vector<cv::Point2d> centres, ideal;
  std::vector<double> ink;
  for (const cv::KeyPoint& k : keypoints) {
    centres.emplace_back(k.pt.x, k.pt.y);
    ink.push_back(0.25 * CV_PI * k.size * k.size);
  }
  if (!centres.empty()) {
    const auto& left = fixture().calibration.left;
    cv::undistortPoints(centres, ideal, left.K, left.D, cv::noArray(), left.K);
  }
  const marker::Identification id = identifier.identify(ideal, ink);
  std::vector<cv::Point2f> pixels;
  for (int i : id.point_index) pixels.push_back(keypoints[i].pt);
  if (!id.identified()) return {};
  return pose.estimate(id.model_index, pixels, nullptr);
}

void BM_SimpleBlobDetectorFirstFrame(benchmark::State& state) {
  const Fixture& f = fixture();
  cv::Ptr<cv::SimpleBlobDetector> detector = simple_blob_detector();
  const marker::PatternIdentifier identifier(f.marker, f.calibration.left.K);
  const marker::PoseEstimator pose(f.marker, f.calibration.left);
  long i = 0, valid = 0;
  while (state.KeepRunning()) {
    valid += simple_blob_pipeline(f.frames[Fixture::step(i++)].left_bgr, *detector, identifier,
                                  pose).ok() ? 1 : 0;
  }
  state.counters["valid"] = benchmark::Counter(static_cast<double>(valid) / static_cast<double>(i));
}
BENCHMARK(BM_SimpleBlobDetectorFirstFrame)->Unit(benchmark::kMillisecond);

void BM_Detect(benchmark::State& state) {
  marker::DotDetector detector;
  cv::Mat grey;
  cv::cvtColor(fixture().frames[0].left_bgr, grey, cv::COLOR_BGR2GRAY);
  std::vector<marker::DotBlob> blobs;
  while (state.KeepRunning()) benchmark::DoNotOptimize(detector.detect(grey, &blobs));
  state.counters["blobs"] = static_cast<double>(blobs.size());
}
BENCHMARK(BM_Detect)->Unit(benchmark::kMillisecond);

void BM_SimpleBlobDetector(benchmark::State& state) {
  cv::Ptr<cv::SimpleBlobDetector> detector = simple_blob_detector();
  cv::Mat grey;
  cv::cvtColor(fixture().frames[0].left_bgr, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::KeyPoint> keypoints;
  while (state.KeepRunning()) detector->detect(grey, keypoints);
  state.counters["blobs"] = static_cast<double>(keypoints.size());
}
BENCHMARK(BM_SimpleBlobDetector)->Unit(benchmark::kMillisecond);

struct Errors {
  double mm = 0.0, deg = 0.0;
  int valid = 0;
  void add(const Eigen::Isometry3d& estimate, const Pose& truth) {
    mm += (estimate.translation() - truth.translation()).norm() * 1e3;
    deg += Eigen::AngleAxisd(estimate.linear().transpose() * truth.linear()).angle() * 180.0 / M_PI;
    ++valid;
  }
  void print(const char* name) const {
    std::printf("  %-28s %2d/%d valid, mean error %.4f mm %.4f deg\n", name, valid, kFrames,
                valid > 0 ? mm / valid : 0.0, valid > 0 ? deg / valid : 0.0);
  }
};

/// Accuracy of each pipeline on the rendered frames (first-frame acquisition each time).
void print_accuracy() {
  const Fixture& f = fixture();
  Errors mono, stereo, simple;
  marker::MarkerTracker mono_tracker = make_tracker(false), stereo_tracker = make_tracker(true);
  cv::Ptr<cv::SimpleBlobDetector> detector = simple_blob_detector();
  const marker::PatternIdentifier identifier(f.marker, f.calibration.left.K);
  const marker::PoseEstimator pose(f.marker, f.calibration.left);
  for (int k = 0; k < kFrames; ++k) {
    mono_tracker.reset();
    stereo_tracker.reset();
    const auto a = mono_tracker.track(f.frames[k].left_bgr, cv::Mat());
    const auto b = stereo_tracker.track(f.frames[k].left_bgr, f.frames[k].right_bgr);
    const marker::PoseResult c = simple_blob_pipeline(f.frames[k].left_bgr, *detector, identifier, pose);
    if (a.pose_valid()) mono.add(a.T_camera_marker, f.truth[k]);
    if (b.pose_valid()) stereo.add(b.T_camera_marker, f.truth[k]);
    if (c.ok()) simple.add(c.estimate.T_camera_marker, f.truth[k]);
  }
  std::printf("accuracy against the renderer's truth:\n");
  mono.print("mono (DotDetector)");
  stereo.print("stereo (DotDetector)");
  simple.print("mono (SimpleBlobDetector)");
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  print_accuracy();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
