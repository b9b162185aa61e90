#include "tracking_evaluation.hpp"

#include "endoscan/core/logging.hpp"
#include "endoscan/core/params.hpp"
#include "endoscan/marker/marker_tracker.hpp"
#include "endoscan/marker/pose_errors.hpp"
#include "scenario.hpp"
#include "sim_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

namespace endoscan::cli {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kWorldStepS = 0.0025;  // the simulator's 400 Hz tick
constexpr int kTicksPerServo = 4;       // 100 Hz servo_cp
constexpr int kTicksPerFrame = 16;      // 25 Hz camera
constexpr double kServoPeriodS = kWorldStepS * kTicksPerServo;
constexpr double kFramePeriodS = kWorldStepS * kTicksPerFrame;
constexpr int kMinVisibleDots = 5;
constexpr double kWrongTransMm = 3.0;
constexpr double kWrongRotDeg = 5.0;

double unit_random(std::mt19937& random) { return static_cast<double>(random()) / 4294967296.0; }
double symmetric_random(std::mt19937& random) { return 2.0 * unit_random(random) - 1.0; }

/// Value at quantile q in [0, 1] (nearest rank); 0 for an empty list.
double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const auto rank = static_cast<std::ptrdiff_t>(std::lround(q * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + rank, values.end());
  return values[static_cast<std::size_t>(rank)];
}

double mean(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() / kDeg;
}

/// Builds the servo setpoints (100 Hz) of the scan motion, leg by leg.
class ScanPathBuilder {
 public:
  ScanPathBuilder(const SimBench& bench, const ScanWorkspace& workspace, std::uint32_t seed)
      : bench_(bench), workspace_(workspace), random_(seed), current_(bench.T_base_ee_centre) {}

  std::vector<Isometry3d> build(double duration_s) {
    while (static_cast<double>(setpoints_.size()) * kServoPeriodS < duration_s) {
      const Isometry3d goal = next_waypoint();
      go_to(goal, 5.0 + 10.0 * unit_random(random_));
      raster();
    }
    return setpoints_;
  }

 private:
  /// A workspace pose 10-20 mm from the current one (the closest try to that band otherwise).
  Isometry3d next_waypoint() {
    Isometry3d best = workspace_pose(bench_, workspace_, random_);
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double distance_mm = (best.translation() - current_.translation()).norm() * 1e3;
      if (distance_mm >= 10.0 && distance_mm <= 20.0) break;
      best = workspace_pose(bench_, workspace_, random_);
    }
    return best;
  }

  /// Three 3 mm strokes 1 mm apart across the view at the current orientation, at 8 mm/s,
  /// heading back toward the centre so the raster stays near the workspace.
  void raster() {
    const double angle_rad = 2.0 * kPi * unit_random(random_);
    Vector3d along = bench_.R_base_camera * Vector3d(std::cos(angle_rad), std::sin(angle_rad), 0.0);
    if (along.dot(bench_.T_base_ee_centre.translation() - current_.translation()) < 0.0) along = -along;
    const Vector3d across = (bench_.R_base_camera * Vector3d::UnitZ()).cross(along);
    for (int stroke = 0; stroke < 3; ++stroke) {
      Isometry3d goal = current_;
      goal.translation() += (stroke % 2 == 0 ? 0.003 : -0.003) * along;
      go_to(goal, 8.0);
      if (stroke == 2) break;
      goal.translation() += 0.001 * across;
      go_to(goal, 8.0);
    }
  }

  /// Lerp + slerp to `goal` at `speed_mm_s` (rotation at most 30 deg/s) with 0.2 s ramps.
  void go_to(const Isometry3d& goal, double speed_mm_s) {
    const double length_mm = (goal.translation() - current_.translation()).norm() * 1e3;
    const double angle_deg = rotation_angle_deg(current_.linear(), goal.linear());
    const double cruise_s = std::max({length_mm / speed_mm_s, angle_deg / 30.0, kServoPeriodS});
    const double ramp_s = std::min(0.2, cruise_s);
    const Eigen::Quaterniond q0(current_.linear()), q1(goal.linear());
    const int steps = static_cast<int>(std::ceil((cruise_s + ramp_s) / kServoPeriodS));
    for (int i = 1; i <= steps; ++i) {
      const double u = progress(std::min(i * kServoPeriodS, cruise_s + ramp_s), cruise_s, ramp_s);
      Isometry3d pose = Isometry3d::Identity();
      pose.linear() = q0.slerp(u, q1).toRotationMatrix();
      pose.translation() = (1.0 - u) * current_.translation() + u * goal.translation();
      setpoints_.push_back(pose);
    }
    current_ = goal;
  }

  /// Fraction of a trapezoidal-velocity leg done at t (0 to 1 over cruise_s + ramp_s).
  static double progress(double t, double cruise_s, double ramp_s) {
    const double end_s = cruise_s + ramp_s;
    if (t < ramp_s) return t * t / (2.0 * ramp_s * cruise_s);
    if (t <= cruise_s) return (t - 0.5 * ramp_s) / cruise_s;
    return 1.0 - (end_s - t) * (end_s - t) / (2.0 * ramp_s * cruise_s);
  }

  const SimBench& bench_;
  ScanWorkspace workspace_;
  std::mt19937 random_;
  Isometry3d current_;
  std::vector<Isometry3d> setpoints_;
};

core::Status load_world(const std::string& scenario_file, std::unique_ptr<sim::World>* world) {
  try {
    core::Params params = core::ParameterFiles::load({scenario_file}).for_node("sim");
    sim::SimRates rates;
    const sim::WorldConfig config = sim::declare_scenario(params, &rates);
    params.check_all_declared();
    *world = std::make_unique<sim::World>(config);
  } catch (const std::exception& error) {
    return core::Status::error(error.what());
  }
  return core::Status::ok();
}

core::Status home_arm(sim::World& world) {
  sim::PsmSim& psm = world.psm();
  if (!psm.state_command("enable").applied() || !psm.state_command("home").applied()) {
    return core::Status::error("the simulated arm refused enable/home (state " +
                               std::string(sim::to_string(psm.operating_state())) + ")");
  }
  return wait_until_still(world, 0.2);
}

/// From home, moves the end effector across the view (orientation kept) until the marker
/// centre lies on the optical axis at its homed depth.
core::Status move_to_centre(SimBench* bench) {
  sim::World& world = *bench->world;
  bench->T_base_ee_home = world.psm().setpoint_cp();
  bench->R_base_camera = world.config().T_camera_base.linear().transpose();
  const Vector3d marker_camera = world.T_camera_marker().translation();
  const Vector3d shift_camera(-marker_camera.x(), -marker_camera.y(), 0.0);
  bench->T_base_ee_centre = bench->T_base_ee_home;
  bench->T_base_ee_centre.translation() += bench->R_base_camera * shift_camera;
  const sim::PsmCommandResult command = world.psm().move_cp(bench->T_base_ee_centre);
  if (!command.applied()) return core::Status::error("move_cp to the centre pose refused: " + command.reason);
  return wait_until_still(world, 0.3);
}

/// Angle between the marker's face normal and the direction back to the camera.
double face_angle_deg(const Isometry3d& T_camera_marker) {
  const Vector3d to_camera = -T_camera_marker.translation().normalized();
  return std::acos(std::clamp(T_camera_marker.linear().col(2).dot(to_camera), -1.0, 1.0)) / kDeg;
}

/// One tracker and the per-frame figures it produced.
struct ModeRun {
  marker::MarkerTracker tracker;
  bool stereo = false;
  TrackingModeResult result;
  std::vector<double> trans_mm, rot_deg, ms, rms_px;
};

/// What the truth says about one frame.
struct FrameTruth {
  Isometry3d T_camera_marker = Isometry3d::Identity();
  int visible_dots = 0;
};

void track_frame(ModeRun* run, const sim::StereoFrame& frame, const FrameTruth& truth) {
  const marker::MarkerObservation observation =
      run->tracker.track(frame.left_bgr, run->stereo ? frame.right_bgr : cv::Mat());
  TrackingModeResult& r = run->result;
  ++r.frames;
  const bool in_view = truth.visible_dots >= kMinVisibleDots;
  if (in_view) ++r.frames_with_marker;
  run->ms.push_back(observation.detect_ms + observation.track_ms + observation.pnp_ms);
  if (!observation.pose_valid()) return;
  ++r.valid_poses;
  if (in_view) ++r.valid_with_marker;
  const double trans_mm = marker::translation_error_mm(observation.T_camera_marker, truth.T_camera_marker);
  const double rot_deg = marker::rotation_error_deg(observation.T_camera_marker, truth.T_camera_marker);
  if (trans_mm > kWrongTransMm || rot_deg > kWrongRotDeg) ++r.wrong_poses;
  run->trans_mm.push_back(trans_mm);
  run->rot_deg.push_back(rot_deg);
  run->rms_px.push_back(observation.reprojection_rms_px);
}

void summarise(ModeRun* run) {
  TrackingModeResult& r = run->result;
  r.mode = run->stereo ? "stereo" : "mono";
  r.detection_rate = r.frames_with_marker > 0 ? static_cast<double>(r.valid_with_marker) / r.frames_with_marker : 0.0;
  r.trans_mm_mean = mean(run->trans_mm);
  r.trans_mm_median = quantile(run->trans_mm, 0.5);
  r.trans_mm_p95 = quantile(run->trans_mm, 0.95);
  r.trans_mm_max = quantile(run->trans_mm, 1.0);
  r.rot_deg_mean = mean(run->rot_deg);
  r.rot_deg_median = quantile(run->rot_deg, 0.5);
  r.rot_deg_p95 = quantile(run->rot_deg, 0.95);
  r.rot_deg_max = quantile(run->rot_deg, 1.0);
  r.ms_per_frame = quantile(run->ms, 0.5);
  r.ms_p95 = quantile(run->ms, 0.95);
  r.reprojection_rms_px = quantile(run->rms_px, 0.5);
}

core::Status validate(const TrackingEvaluationOptions& options) {
  if (options.frames < 10 || options.frames > 10000) {
    return core::Status::error("--frames must be in [10, 10000], got " + std::to_string(options.frames));
  }
  if (!(options.exposure_ms >= 0.0 && options.exposure_ms <= 40.0)) {
    return core::Status::error("--exposure-ms must be in [0, 40] (one camera period), got " +
                               std::to_string(options.exposure_ms));
  }
  const ScanWorkspace& w = options.workspace;
  if (!(w.half_width_mm >= 0.0 && w.half_width_mm <= 30.0 && w.half_depth_mm >= 0.0 && w.half_depth_mm <= 20.0 &&
        w.max_wrist_deg >= 0.0 && w.max_wrist_deg <= 45.0)) {
    return core::Status::error("scan workspace out of range: half width [0, 30] mm, half depth [0, 20] mm, "
                               "wrist [0, 45] deg");
  }
  return core::Status::ok();
}

core::Status init_trackers(const SimBench& bench, std::vector<std::unique_ptr<ModeRun>>* runs, bool* default_stereo) {
  *default_stereo = marker::TrackerOptions{}.use_stereo;
  for (const bool stereo : {false, true}) {
    auto run = std::make_unique<ModeRun>();
    run->stereo = stereo;
    marker::TrackerOptions tracker_options;
    tracker_options.use_stereo = stereo;
    if (core::Status s = run->tracker.init(*bench.marker, bench.calibration, tracker_options); !s) {
      return core::Status::error("marker tracker (" + std::string(stereo ? "stereo" : "mono") + "): " + s.message());
    }
    runs->push_back(std::move(run));
  }
  return core::Status::ok();
}

/// The motion figures: path length and largest wrist rotation of the first `used` setpoints.
void describe_path(const std::vector<Isometry3d>& setpoints, std::size_t used, const Isometry3d& centre,
                   TrackingResults* results) {
  for (std::size_t i = 1; i < std::min(used, setpoints.size()); ++i) {
    results->path_mm += (setpoints[i].translation() - setpoints[i - 1].translation()).norm() * 1e3;
    results->max_wrist_deg = std::max(results->max_wrist_deg, rotation_angle_deg(centre.linear(), setpoints[i].linear()));
  }
}

/// Largest displacement (px) of a dot visible in both frames.
double dot_motion_px(const std::vector<sim::MarkerDotTruth>& before, const std::vector<sim::MarkerDotTruth>& after) {
  double largest = 0.0;
  for (std::size_t i = 0; i < before.size() && i < after.size(); ++i) {
    if (before[i].visible && after[i].visible) largest = std::max(largest, (after[i].pixel - before[i].pixel).norm());
  }
  return largest;
}

int visible_dots(const std::vector<sim::MarkerDotTruth>& dots) {
  return static_cast<int>(std::count_if(dots.begin(), dots.end(), [](const sim::MarkerDotTruth& d) { return d.visible; }));
}

/// Steps the world through the setpoints, rendering and tracking every camera frame.
class ScanRunner {
 public:
  ScanRunner(SimBench& bench, const TrackingEvaluationOptions& options, std::vector<std::unique_ptr<ModeRun>>& runs,
             TrackingResults* results)
      : bench_(bench), options_(options), runs_(runs), results_(results),
        exposure_ticks_(static_cast<int>(std::lround(options.exposure_ms * 1e-3 / kWorldStepS))) {}

  core::Status run(const std::vector<Isometry3d>& setpoints) {
    sim::World& world = *bench_.world;
    tip_history_.assign(static_cast<std::size_t>(exposure_ticks_) + 1, world.T_camera_tip());
    int frames = 0;
    for (std::size_t tick = 1; frames < options_.frames; ++tick) {
      if (tick % kTicksPerServo == 0) {
        const std::size_t index = std::min(tick / kTicksPerServo - 1, setpoints.size() - 1);
        const sim::PsmCommandResult command = world.psm().servo_cp(setpoints[index]);
        if (!command.applied()) return core::Status::error("servo_cp " + std::to_string(index) + ": " + command.reason);
      }
      world.step(kWorldStepS);
      tip_history_.pop_front();
      tip_history_.push_back(world.T_camera_tip());
      if (tick % kTicksPerFrame == 0) {
        frame(world);
        ++frames;
      }
    }
    return core::Status::ok();
  }

 private:
  void frame(sim::World& world) {
    // The shutter opened exposure_ticks_ steps ago; the history's front is that pose.
    const sim::StereoFrame image = world.render_stereo(tip_history_.front());
    const FrameTruth truth{world.T_camera_marker(), visible_dots(image.left_dots)};
    for (auto& run : runs_) track_frame(run.get(), image, truth);
    // The frame's line in a debug log shows where a drop-out happened and why (off the image,
    // the face turned away).
    const Vector3d marker_camera = truth.T_camera_marker.translation();
    core::logger("evaluate")->debug("frame {}: {} dots visible, marker at ({:.1f}, {:.1f}, {:.1f}) mm, face {:.1f} deg off "
                                    "the line of sight; valid poses so far mono {}, stereo {}",
                                    runs_[0]->result.frames, truth.visible_dots, marker_camera.x() * 1e3,
                                    marker_camera.y() * 1e3, marker_camera.z() * 1e3,
                                    face_angle_deg(truth.T_camera_marker), runs_[0]->result.valid_poses,
                                    runs_[1]->result.valid_poses);
    if (!last_dots_.empty()) {
      results_->truth_image_motion_px = std::max(results_->truth_image_motion_px, dot_motion_px(last_dots_, image.left_dots));
      const double speed = (truth.T_camera_marker.translation() - last_marker_.translation()).norm() * 1e3 / kFramePeriodS;
      results_->max_speed_mm_s = std::max(results_->max_speed_mm_s, speed);
    }
    last_dots_ = image.left_dots;
    last_marker_ = truth.T_camera_marker;
  }

  SimBench& bench_;
  const TrackingEvaluationOptions& options_;
  std::vector<std::unique_ptr<ModeRun>>& runs_;
  TrackingResults* results_;
  int exposure_ticks_;
  std::deque<Isometry3d> tip_history_;
  std::vector<sim::MarkerDotTruth> last_dots_;
  Isometry3d last_marker_ = Isometry3d::Identity();
};

nlohmann::json mode_json(const TrackingModeResult& r) {
  return {{"frames", r.frames},
          {"frames_with_marker", r.frames_with_marker},
          {"valid_poses", r.valid_poses},
          {"detection_rate", r.detection_rate},
          {"wrong_poses", r.wrong_poses},
          {"trans_mm_mean", r.trans_mm_mean},
          {"trans_mm_median", r.trans_mm_median},
          {"trans_mm_p95", r.trans_mm_p95},
          {"trans_mm_max", r.trans_mm_max},
          {"rot_deg_mean", r.rot_deg_mean},
          {"rot_deg_median", r.rot_deg_median},
          {"rot_deg_p95", r.rot_deg_p95},
          {"rot_deg_max", r.rot_deg_max},
          {"ms_per_frame", r.ms_per_frame},
          {"ms_p95", r.ms_p95},
          {"reprojection_rms_px", r.reprojection_rms_px}};
}

}  // namespace

Eigen::Isometry3d workspace_pose(const SimBench& bench, const ScanWorkspace& workspace, std::mt19937& random) {
  const double wrist_rad = workspace.max_wrist_deg * kDeg;
  Isometry3d pose = bench.T_base_ee_centre;
  pose.linear() = bench.T_base_ee_centre.linear() *
                  (Eigen::AngleAxisd(wrist_rad * symmetric_random(random), Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(wrist_rad * symmetric_random(random), Vector3d::UnitX()) *
                   Eigen::AngleAxisd(wrist_rad * symmetric_random(random), Vector3d::UnitY()))
                      .toRotationMatrix();
  const Vector3d offset_camera_mm(workspace.half_width_mm * symmetric_random(random),
                                  workspace.half_width_mm * symmetric_random(random),
                                  workspace.half_depth_mm * symmetric_random(random));
  pose.translation() += bench.R_base_camera * offset_camera_mm * 1e-3;
  return pose;
}

core::Status wait_until_still(sim::World& world, double settle_s, double timeout_s) {
  sim::PsmSim& psm = world.psm();
  const double start_s = psm.time_s();
  while (psm.is_busy() || !psm.is_homed()) {
    if (psm.operating_state() == sim::CrtkState::kFault) {
      return core::Status::error("the simulated arm faulted while moving; see its events");
    }
    if (psm.time_s() - start_s > timeout_s) {
      return core::Status::error("the simulated arm is still moving after " + std::to_string(timeout_s) + " s");
    }
    world.step(kServoPeriodS);
  }
  const auto settle_steps = std::lround(settle_s / kServoPeriodS);
  for (long i = 0; i < settle_steps; ++i) world.step(kServoPeriodS);
  return core::Status::ok();
}

core::Status open_sim_bench(const std::string& scenario_file, SimBench* bench) {
  if (core::Status s = load_world(scenario_file, &bench->world); !s) return s;
  try {
    bench->marker = std::make_unique<marker::Marker>(marker::Marker::load(bench->world->config().marker_file));
  } catch (const std::exception& error) {
    return core::Status::error(error.what());
  }
  bench->calibration = sim::exact_calibration(bench->world->camera());
  if (core::Status s = home_arm(*bench->world); !s) return s;
  return move_to_centre(bench);
}

core::Status evaluate_tracking(const TrackingEvaluationOptions& options, TrackingResults* results) {
  if (core::Status s = validate(options); !s) return s;
  SimBench bench;
  if (core::Status s = open_sim_bench(options.scenario_file, &bench); !s) return s;
  std::vector<std::unique_ptr<ModeRun>> runs;
  *results = TrackingResults{};
  if (core::Status s = init_trackers(bench, &runs, &results->default_is_stereo); !s) return s;
  const std::vector<Isometry3d> setpoints =
      ScanPathBuilder(bench, options.workspace, options.seed).build(options.frames * kFramePeriodS + 1.0);
  describe_path(setpoints, static_cast<std::size_t>(options.frames) * kTicksPerFrame / kTicksPerServo,
                bench.T_base_ee_centre, results);
  ScanRunner runner(bench, options, runs, results);
  if (core::Status s = runner.run(setpoints); !s) return s;
  for (auto& run : runs) summarise(run.get());
  results->mono = runs[0]->result;
  results->stereo = runs[1]->result;
  core::logger("evaluate")->info("tracked {} frames, mono and stereo", options.frames);
  return core::Status::ok();
}

nlohmann::json tracking_results_json(const TrackingEvaluationOptions& options, const TrackingResults& results) {
  const TrackingModeResult& d = results.by_default();
  nlohmann::json out;
  out["scenario"] = options.scenario_file;
  out["frames"] = options.frames;
  out["exposure_ms"] = options.exposure_ms;
  out["seed"] = options.seed;
  out["default_mode"] = d.mode;
  out["trans_mm_mean"] = d.trans_mm_mean;
  out["rot_deg_mean"] = d.rot_deg_mean;
  out["detection_rate"] = d.detection_rate;
  out["ms_per_frame"] = d.ms_per_frame;
  out["wrong_poses"] = d.wrong_poses;
  out["mono"] = mode_json(results.mono);
  out["stereo"] = mode_json(results.stereo);
  out["motion"] = {{"path_mm", results.path_mm},
                   {"mean_speed_mm_s", results.path_mm / (options.frames * kFramePeriodS)},
                   {"max_marker_speed_mm_s", results.max_speed_mm_s},
                   {"max_wrist_deg", results.max_wrist_deg},
                   {"max_dot_motion_px_per_frame", results.truth_image_motion_px},
                   {"workspace_half_width_mm", options.workspace.half_width_mm},
                   {"workspace_half_depth_mm", options.workspace.half_depth_mm},
                   {"workspace_max_wrist_deg", options.workspace.max_wrist_deg}};
  return out;
}

}  // namespace endoscan::cli
