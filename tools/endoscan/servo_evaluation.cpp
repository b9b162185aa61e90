#include "servo_evaluation.hpp"

#include "endoscan/core/logging.hpp"
#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/marker/marker_tracker.hpp"
#include "endoscan/marker/pose_errors.hpp"
#include "endoscan/scan/global_trajectory.hpp"
#include "endoscan/scan/kalman_pose_filter.hpp"
#include "endoscan/scan/local_trajectory.hpp"
#include "endoscan/scan/safety_supervisor.hpp"
#include "endoscan/scan/servo_law.hpp"
#include "endoscan/scan/start_pose.hpp"
#include "endoscan/scan/waypoint_follower.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <numeric>

namespace endoscan::cli {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr double kWorldStepS = 0.0025;          // the simulator's 400 Hz tick
constexpr std::int64_t kNsPerTick = 2'500'000;
constexpr int kTicksPerControl = 4;             // 100 Hz servo_cp
constexpr int kTicksPerFrame = 16;              // 25 Hz camera
constexpr double kPrerollS = 0.4;               // the filter's first frames, the arm still
constexpr double kStandbySettleS = 0.5;
constexpr double kBoxMarginMm = 5.0;
constexpr double kSurfaceBelowPathMm = 2.0;     // a virtual surface under the free-space path
constexpr double kBoxSampleS = 0.1;

constexpr const char* kNominalHandEye = "nominal";

std::int64_t ms_to_ns(double ms) { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }

core::Status check_range(const char* option, double value, double low, double high) {
  if (value >= low && value <= high) return core::Status::ok();
  return core::Status::error(std::string(option) + " must be in [" + std::to_string(low) + ", " +
                             std::to_string(high) + "], got " + std::to_string(value));
}

core::Status validate(const ServoEvaluationOptions& o) {
  if (o.trials < 1 || o.trials > 100) {
    return core::Status::error("--trials must be in [1, 100], got " + std::to_string(o.trials));
  }
  if (o.pattern != scan::Pattern::kSpiral && o.pattern != scan::Pattern::kRaster) {
    return core::Status::error("--pattern must be spiral or raster");
  }
  const std::vector<core::Status> checks = {
      check_range("--width-mm", o.width_mm, 0.2, 5.0),
      check_range("--scan-speed-mm-s", o.scan_speed_mm_s, 0.1, 10.0),
      check_range("--approach-speed-mm-s", o.approach_speed_mm_s, 0.1, 20.0),
      check_range("--angular-speed-deg-s", o.angular_speed_deg_s, 1.0, 90.0),
      check_range("--hover-mm", o.hover_mm, 0.0, 10.0),
      check_range("--min-approach-mm", o.min_approach_mm, 0.0, 30.0),
      check_range("--max-approach-mm", o.max_approach_mm, o.min_approach_mm, 40.0),
      check_range("--lead-ms", o.lead_ms, 0.0, 200.0),
      check_range("--gain", o.gain, 0.01, 1.0),
      check_range("--camera-latency-ms", o.camera_latency_ms, 0.0, 200.0),
      check_range("--exposure-ms", o.exposure_ms, 0.0, 40.0),
      check_range("--filter-psd-translation", o.filter_psd_translation, 1e-12, 1.0),
      check_range("--filter-psd-rotation", o.filter_psd_rotation, 1e-9, 10.0)};
  for (const core::Status& s : checks) {
    if (!s) return s;
  }
  return core::Status::ok();
}

/// The hand-eye file: the option, or the scenario's ../calib (config/calib for config/sim).
std::string hand_eye_file(const ServoEvaluationOptions& options) {
  if (!options.hand_eye_file.empty()) return options.hand_eye_file;
  const std::filesystem::path scenario(options.scenario_file);
  return (scenario.parent_path() / ".." / "calib" / "hand_eye.yaml").lexically_normal().string();
}

core::Status read_hand_eye(const std::string& file, scan::ServoCalibration* calibration) {
  marker::HandEyeCalibration hand_eye;
  if (core::Status s = marker::read_hand_eye_calibration(file, &hand_eye); !s) {
    return core::Status::error("--hand-eye: " + s.message());
  }
  calibration->T_effector_marker = hand_eye.result.T_ee_marker;
  calibration->T_base_camera = hand_eye.result.T_camera_base.inverse();
  return core::Status::ok();
}

/// T_B^C, T_E^M and T_M^D as the system would use them: the hand-eye file, and the probe-tip
/// file if one is given, else the bench's exact T_M^D. "nominal" instead of a hand-eye file: the
/// simulator's designed T_C^B and T_E^M.
core::Status load_calibration(const ServoEvaluationOptions& options, const SimBench& bench,
                              scan::ServoCalibration* calibration, ServoEvaluationResults* results) {
  results->hand_eye_file = hand_eye_file(options);
  calibration->T_marker_tip = bench.world->instrument().T_M_D();
  if (results->hand_eye_file == kNominalHandEye) {
    // The set-up as designed: what KM would use without a hand-eye calibration.
    calibration->T_base_camera = bench.world->config().T_camera_base.inverse();
    calibration->T_effector_marker = bench.world->T_ee_tip() * calibration->T_marker_tip.inverse();
  } else if (core::Status s = read_hand_eye(results->hand_eye_file, calibration); !s) {
    return s;
  }
  results->probe_tip_source = "exact";
  if (!options.probe_tip_file.empty()) {
    marker::ProbeTipCalibration probe_tip;
    if (core::Status s = marker::read_probe_tip_calibration(options.probe_tip_file, &probe_tip); !s) {
      return core::Status::error("--probe-tip: " + s.message());
    }
    calibration->T_marker_tip = probe_tip.T_marker_tip;
    results->probe_tip_source = options.probe_tip_file;
  }
  return scan::validate(*calibration);
}

ServoErrorStats error_stats(const std::vector<double>& trans_mm, const std::vector<double>& rot_deg) {
  ServoErrorStats s;
  s.steps = static_cast<int>(trans_mm.size());
  if (trans_mm.empty()) return s;
  const auto mean_std = [](const std::vector<double>& v, double* mean, double* std_dev, double* largest) {
    *mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    double sum_sq = 0.0;
    for (const double x : v) sum_sq += (x - *mean) * (x - *mean);
    *std_dev = std::sqrt(sum_sq / static_cast<double>(v.size()));
    *largest = *std::max_element(v.begin(), v.end());
  };
  mean_std(trans_mm, &s.trans_mm_mean, &s.trans_mm_std, &s.trans_mm_max);
  mean_std(rot_deg, &s.rot_deg_mean, &s.rot_deg_std, &s.rot_deg_max);
  return s;
}

/// One trial's trajectory in the camera frame (T_C^D*): the global approach followed at the
/// approach speed, then the local scan at the scan speed.
class TrialPath {
 public:
  core::Status plan(const Isometry3d& T_camera_standby, const Isometry3d& T_camera_start,
                    const ServoEvaluationOptions& options) {
    scan::GlobalTrajectoryOptions global_options;
    global_options.hover_mm = options.hover_mm;
    std::vector<scan::Waypoint> global, local;
    if (core::Status s = scan::plan_global_trajectory(T_camera_standby, T_camera_start, global_options, &global); !s) {
      return s;
    }
    scan::LocalTrajectoryOptions local_options;
    local_options.pattern = options.pattern;
    local_options.width_mm = options.width_mm;
    if (core::Status s = scan::plan_local_trajectory(T_camera_start, local_options, &local); !s) return s;
    if (core::Status s = follow(global, options.approach_speed_mm_s, options, &global_); !s) return s;
    if (core::Status s = follow(local, options.scan_speed_mm_s, options, &local_); !s) return s;
    waypoints_ = static_cast<int>(global.size() + local.size());
    path_mm_ = (global.back().arc_length_m + local.back().arc_length_m) * 1e3;
    start_ = T_camera_start;
    return core::Status::ok();
  }

  /// T_C^D* at t_s since the start (the last waypoint held past the end).
  Isometry3d desired(double t_s) const {
    scan::FollowerSample sample;
    const bool in_global = t_s < global_.duration_s();
    const core::Status s =
        in_global ? global_.sample(t_s, &sample) : local_.sample(t_s - global_.duration_s(), &sample);
    return s ? sample.pose : start_;
  }

  double duration_s() const { return global_.duration_s() + local_.duration_s(); }
  int waypoints() const { return waypoints_; }
  double path_mm() const { return path_mm_; }
  const Isometry3d& start() const { return start_; }

 private:
  static core::Status follow(const std::vector<scan::Waypoint>& waypoints, double speed_mm_s,
                             const ServoEvaluationOptions& options, scan::WaypointFollower* follower) {
    std::vector<Isometry3d> poses;
    poses.reserve(waypoints.size());
    for (const scan::Waypoint& w : waypoints) poses.push_back(w.pose);
    return follower->set_path(poses, {speed_mm_s, options.angular_speed_deg_s});
  }

  scan::WaypointFollower global_, local_;
  int waypoints_ = 0;
  double path_mm_ = 0.0;
  Isometry3d start_ = Isometry3d::Identity();
};

/// measured_cp at one world step.
struct StampedPose {
  std::int64_t stamp_ns = 0;
  Isometry3d pose = Isometry3d::Identity();
};
constexpr std::size_t kMeasuredHistory = 400;  // 1 s of world steps, beyond any camera latency

/// A camera pose waiting for its latency to pass before the filter sees it.
struct PendingFrame {
  std::int64_t stamp_ns = 0;
  bool valid = false;
  Isometry3d T_camera_tip = Isometry3d::Identity();
};

/// Steps one bench's world and closes the loop of one mode: camera frames at 25 Hz tracked
/// into the filter (VS), a servo command every 10 ms through the supervisor, the true tip
/// error against the desired pose recorded at every control step.
class ServoRunner {
 public:
  ServoRunner(SimBench& bench, const ServoEvaluationOptions& options, const scan::ServoCalibration& calibration,
              scan::ServoMode mode)
      : bench_(bench), world_(*bench.world), options_(options), calibration_(calibration), mode_(mode),
        exposure_ticks_(static_cast<int>(std::lround(options.exposure_ms * 1e-3 / kWorldStepS))) {}

  core::Status init() {
    if (core::Status s = tracker_.init(*bench_.marker, bench_.calibration, marker::TrackerOptions{}); !s) {
      return core::Status::error("marker tracker: " + s.message());
    }
    scan::PoseFilterOptions filter_options;
    filter_options.accel_psd_translation = options_.filter_psd_translation;
    filter_options.accel_psd_rotation = options_.filter_psd_rotation;
    if (core::Status s = filter_.configure(filter_options); !s) return s;
    scan::ServoLawOptions law_options;
    law_options.mode = mode_;
    law_options.gain = options_.gain;
    if (core::Status s = law_.configure(law_options, calibration_); !s) return s;
    scan::SafetyOptions safety;
    safety.T_ee_tip = law_.T_effector_tip();
    safety.watch_pose = safety.watch_tracking = visual();
    return supervisor_.configure(safety);
  }

  /// Steps the world for `duration_s` with the arm holding still (frames tracked in VS).
  core::Status preroll(double duration_s) {
    const auto ticks = std::lround(duration_s / kWorldStepS);
    for (long i = 0; i < ticks; ++i) {
      if (core::Status s = tick(nullptr, 0.0, nullptr); !s) return s;
    }
    return core::Status::ok();
  }

  /// The filter's tip pose now (VS only).
  core::Status estimate_tip(Isometry3d* T_camera_tip) const {
    scan::PoseEstimate estimate;
    if (core::Status s = filter_.estimate_at(now_ns(), &estimate); !s) {
      return core::Status::error("no probe pose from the camera at the standby pose: " + s.message());
    }
    *T_camera_tip = estimate.pose;
    return core::Status::ok();
  }

  /// Guards the trajectory's box in the base frame (from the calibration, as the executive
  /// would), with a virtual surface, normal to the start pose, just below the path's deepest
  /// point: the probe scans in free space.
  core::Status set_region(const TrialPath& path) {
    const Isometry3d T_base_start = calibration_.T_base_camera * path.start();
    const Vector3d inward = T_base_start.linear().col(2);
    Eigen::AlignedBox3d box;
    double deepest_m = 0.0;  // along the inward normal from the start
    const auto samples = static_cast<int>(std::ceil(path.duration_s() / kBoxSampleS)) + 1;
    for (int i = 0; i <= samples; ++i) {
      const Vector3d p = calibration_.T_base_camera * path.desired(i * kBoxSampleS).translation();
      box.extend(p);
      deepest_m = std::max(deepest_m, inward.dot(p - T_base_start.translation()));
    }
    scan::SafetyRegion region;
    region.id = "servo evaluation";
    region.T_base_box.translation() = box.center();
    region.half_extents_mm = box.sizes() * 0.5e3 + Vector3d::Constant(kBoxMarginMm);
    region.inward_normal = inward;
    region.surface_point_m = T_base_start.translation() + (deepest_m + kSurfaceBelowPathMm * 1e-3) * inward;
    return supervisor_.set_region(region);
  }

  /// Follows the path from its start, one control step every 10 ms until its end.
  core::Status follow(const TrialPath& path, ServoRunResult* result) {
    const std::int64_t start_tick = tick_;
    const auto end_tick = start_tick + static_cast<std::int64_t>(std::ceil(path.duration_s() / kWorldStepS));
    while (tick_ <= end_tick) {
      const double t_s = static_cast<double>(tick_ - start_tick) * kWorldStepS;
      if (core::Status s = tick(&path, t_s, result); !s) return s;
    }
    result->frames = frames_;
    result->tracked_frames = tracked_frames_;
    result->errors = error_stats(result->trans_mm, result->rot_deg);
    return core::Status::ok();
  }

 private:
  bool visual() const { return mode_ == scan::ServoMode::kVisual; }
  std::int64_t now_ns() const { return tick_ * kNsPerTick; }

  /// One 2.5 ms world step: measurements due, a control step (every 4th), the world, a frame.
  core::Status tick(const TrialPath* path, double t_s, ServoRunResult* result) {
    deliver_frames();
    if (path != nullptr && tick_ % kTicksPerControl == 0) {
      if (core::Status s = control(*path, t_s, result); !s) return s;
    }
    world_.step(kWorldStepS);
    ++tick_;
    record_measured();
    if (world_.psm().operating_state() == sim::CrtkState::kFault) {
      return core::Status::error("the simulated arm faulted at t = " + std::to_string(t_s) + " s; see its events");
    }
    if (visual()) {
      tip_history_.push_back(world_.T_camera_tip());
      while (static_cast<int>(tip_history_.size()) > exposure_ticks_ + 1) tip_history_.pop_front();
      if (tick_ % kTicksPerFrame == 0) frame();
    }
    return core::Status::ok();
  }

  /// Renders (the shutter open for the exposure before now) and tracks; the pose waits for
  /// the latency before the filter sees it.
  void frame() {
    const sim::StereoFrame image = world_.render_stereo(tip_history_.front());
    const marker::MarkerObservation observation = tracker_.track(image.left_bgr, cv::Mat());
    ++frames_;
    PendingFrame pending{now_ns(), observation.pose_valid(), Isometry3d::Identity()};
    if (pending.valid) {
      ++tracked_frames_;
      pending.T_camera_tip = observation.T_camera_marker * calibration_.T_marker_tip;
    }
    pending_.push_back(pending);
  }

  void deliver_frames() {
    while (!pending_.empty() && pending_.front().stamp_ns + ms_to_ns(options_.camera_latency_ms) <= now_ns()) {
      const PendingFrame& f = pending_.front();
      supervisor_.feed_tracking(f.valid, f.stamp_ns);
      if (f.valid) {
        scan::CameraPoseMeasurement m;
        m.stamp_ns = f.stamp_ns;
        m.position_m = f.T_camera_tip.translation();
        m.orientation = Eigen::Quaterniond(f.T_camera_tip.linear());
        if (core::Status s = filter_.add_camera(m); !s) core::logger("evaluate")->warn("pose filter: {}", s.message());
      }
      pending_.pop_front();
    }
  }

  /// The error now, then the command aimed lead_ms ahead, through the supervisor to the arm.
  core::Status control(const TrialPath& path, double t_s, ServoRunResult* result) {
    const Isometry3d truth = world_.T_camera_tip();
    const Isometry3d desired = path.desired(t_s);
    result->trans_mm.push_back(marker::translation_error_mm(truth, desired));
    result->rot_deg.push_back(marker::rotation_error_deg(truth, desired));
    feed_supervisor();
    Isometry3d command = Isometry3d::Identity();
    if (!servo_command(path.desired(t_s + options_.lead_ms * 1e-3), &command)) {
      ++result->commands_held;
      return core::Status::ok();
    }
    const scan::SafetyDecision decision = supervisor_.check({now_ns(), command}, now_ns());
    if (!decision.sends()) {
      if (result->commands_held == 0) core::logger("evaluate")->debug("first held command: {}", decision.message);
      ++result->commands_held;
      return core::Status::ok();
    }
    ++result->commands_sent;
    if (decision.action == scan::SafetyAction::kClamp) ++result->commands_clamped;
    const sim::PsmCommandResult sent = world_.psm().servo_cp(decision.command->T_base_ee);
    if (!sent.applied()) {
      return core::Status::error("servo_cp refused at t = " + std::to_string(t_s) + " s: " + sent.reason);
    }
    return core::Status::ok();
  }

  void feed_supervisor() {
    sim::PsmSim& psm = world_.psm();
    supervisor_.feed_robot_state(sim::to_string(psm.operating_state()), psm.is_homed(), psm.is_busy());
    if (core::Status s = supervisor_.feed_measured_cp(psm.measured_cp(), now_ns()); !s) {
      core::logger("evaluate")->warn("{}", s.message());
    }
  }

  /// KM, or VS on the filter's estimate at its newest camera stamp paired with measured_cp at
  /// that instant; false when VS has no estimate. Pairing with the current measured_cp instead
  /// re-applies the same correction every 10 ms until the next 25 Hz frame: the loop rang and
  /// lost the marker within a second.
  bool servo_command(const Isometry3d& desired, Isometry3d* command) {
    if (!visual()) return static_cast<bool>(law_.kinematic_command(desired, command));
    scan::PoseEstimate estimate;
    if (!filter_.initialized() || !filter_.estimate_at(filter_.newest_stamp_ns(), &estimate)) return false;
    supervisor_.feed_pose(estimate.stamp_ns);
    const scan::ServoInput input{measured_at(estimate.stamp_ns), estimate.pose, desired};
    return static_cast<bool>(law_.visual_command(input, command));
  }

  /// measured_cp at the last world step at or before stamp_ns (the oldest kept otherwise).
  Isometry3d measured_at(std::int64_t stamp_ns) const {
    auto it = std::upper_bound(measured_history_.begin(), measured_history_.end(), stamp_ns,
                               [](std::int64_t stamp, const StampedPose& p) { return stamp < p.stamp_ns; });
    if (it != measured_history_.begin()) --it;
    return it->pose;
  }

  void record_measured() {
    measured_history_.push_back({now_ns(), world_.psm().measured_cp()});
    while (measured_history_.size() > kMeasuredHistory) measured_history_.pop_front();
  }

  SimBench& bench_;
  sim::World& world_;
  const ServoEvaluationOptions& options_;
  const scan::ServoCalibration& calibration_;
  scan::ServoMode mode_;
  int exposure_ticks_;
  marker::MarkerTracker tracker_;
  scan::KalmanPoseFilter filter_;
  scan::ServoLaw law_;
  scan::SafetySupervisor supervisor_;
  std::int64_t tick_ = 0;
  std::deque<Isometry3d> tip_history_;
  std::deque<PendingFrame> pending_;
  std::deque<StampedPose> measured_history_;
  int frames_ = 0;
  int tracked_frames_ = 0;
};

/// A trial's standby and start end-effector poses: workspace poses min-max_approach_mm apart
/// (the closest try to that band otherwise).
struct TrialPoses {
  Isometry3d T_base_standby = Isometry3d::Identity();
  Isometry3d T_base_start = Isometry3d::Identity();
};

TrialPoses draw_trial(const SimBench& bench, const ServoEvaluationOptions& options, std::mt19937& random) {
  TrialPoses poses;
  poses.T_base_standby = workspace_pose(bench, options.workspace, random);
  double best_miss_mm = 1e9;
  for (int attempt = 0; attempt < 200 && best_miss_mm > 0.0; ++attempt) {
    const Isometry3d candidate = workspace_pose(bench, options.workspace, random);
    const double distance_mm = (candidate.translation() - poses.T_base_standby.translation()).norm() * 1e3;
    const double miss_mm =
        std::max({0.0, options.min_approach_mm - distance_mm, distance_mm - options.max_approach_mm});
    if (miss_mm < best_miss_mm) {
      best_miss_mm = miss_mm;
      poses.T_base_start = candidate;
    }
  }
  return poses;
}

/// A fresh bench with the arm still at the trial's standby pose: both runs start alike.
core::Status bench_at_standby(const ServoEvaluationOptions& options, const TrialPoses& poses, SimBench* bench) {
  if (core::Status s = open_sim_bench(options.scenario_file, bench); !s) return s;
  const sim::PsmCommandResult command = bench->world->psm().move_cp(poses.T_base_standby);
  if (!command.applied()) return core::Status::error("move_cp to the standby pose refused: " + command.reason);
  return wait_until_still(*bench->world, kStandbySettleS);
}

/// The VS run: plans the trajectory from the camera's tip pose at standby, then follows it.
core::Status run_visual(const ServoEvaluationOptions& options, const scan::ServoCalibration& calibration,
                        const TrialPoses& poses, TrialPath* path, ServoTrialResult* trial) {
  SimBench bench;
  if (core::Status s = bench_at_standby(options, poses, &bench); !s) return s;
  ServoRunner runner(bench, options, calibration, scan::ServoMode::kVisual);
  if (core::Status s = runner.init(); !s) return s;
  if (core::Status s = runner.preroll(kPrerollS); !s) return s;
  Isometry3d T_camera_standby = Isometry3d::Identity();
  if (core::Status s = runner.estimate_tip(&T_camera_standby); !s) return s;
  // Turned about the probe axis so that the marker faces the camera, as the planner turns every
  // start pose of a scan: a drawn start left as it is put the marker of one nominal-hand-eye
  // trial 51 deg off the line of sight, where the tracker lost it for most of the trial.
  const Isometry3d T_camera_start = scan::face_marker_to_camera(
      calibration.T_base_camera.inverse() * poses.T_base_start * calibration.T_effector_marker * calibration.T_marker_tip,
      calibration.T_marker_tip.inverse());
  if (core::Status s = path->plan(T_camera_standby, T_camera_start, options); !s) {
    return core::Status::error("trajectory: " + s.message());
  }
  if (core::Status s = runner.set_region(*path); !s) return s;
  trial->waypoints = path->waypoints();
  trial->path_mm = path->path_mm();
  trial->duration_s = path->duration_s();
  return runner.follow(*path, &trial->vs);
}

core::Status run_kinematic(const ServoEvaluationOptions& options, const scan::ServoCalibration& calibration,
                           const TrialPoses& poses, const TrialPath& path, ServoTrialResult* trial) {
  SimBench bench;
  if (core::Status s = bench_at_standby(options, poses, &bench); !s) return s;
  ServoRunner runner(bench, options, calibration, scan::ServoMode::kKinematic);
  if (core::Status s = runner.init(); !s) return s;
  if (core::Status s = runner.preroll(kPrerollS); !s) return s;
  if (core::Status s = runner.set_region(path); !s) return s;
  return runner.follow(path, &trial->km);
}

/// How far the probe-tip calibration is from the simulator's T_M^D.
void compare_with_truth(const SimBench& bench, const scan::ServoCalibration& calibration,
                        ServoEvaluationResults* results) {
  const Isometry3d truth = bench.world->instrument().T_M_D();
  results->T_marker_tip_error_mm = marker::translation_error_mm(calibration.T_marker_tip, truth);
  results->T_marker_tip_error_deg = marker::rotation_error_deg(calibration.T_marker_tip, truth);
}

nlohmann::json stats_json(const ServoErrorStats& s) {
  return {{"trans_mm_mean", s.trans_mm_mean}, {"trans_mm_std", s.trans_mm_std}, {"rot_deg_mean", s.rot_deg_mean},
          {"rot_deg_std", s.rot_deg_std},     {"trans_mm_max", s.trans_mm_max}, {"rot_deg_max", s.rot_deg_max},
          {"steps", s.steps}};
}

nlohmann::json run_json(const ServoRunResult& r) {
  nlohmann::json out = stats_json(r.errors);
  out["frames"] = r.frames;
  out["tracked_frames"] = r.tracked_frames;
  out["commands_sent"] = r.commands_sent;
  out["commands_clamped"] = r.commands_clamped;
  out["commands_held"] = r.commands_held;
  return out;
}

}  // namespace

core::Status evaluate_servo(const ServoEvaluationOptions& options, ServoEvaluationResults* results,
                            const std::function<void(const ServoTrialResult&)>& on_trial) {
  if (core::Status s = validate(options); !s) return s;
  *results = ServoEvaluationResults{};
  SimBench reference;  // where the workspace lies; also the truth the calibration is compared with
  if (core::Status s = open_sim_bench(options.scenario_file, &reference); !s) return s;
  scan::ServoCalibration calibration;
  if (core::Status s = load_calibration(options, reference, &calibration, results); !s) return s;
  compare_with_truth(reference, calibration, results);
  std::mt19937 random(options.seed);
  std::vector<double> vs_trans, vs_rot, km_trans, km_rot;
  for (int i = 1; i <= options.trials; ++i) {
    ServoTrialResult trial;
    trial.trial = i;
    const TrialPoses poses = draw_trial(reference, options, random);
    TrialPath path;
    if (core::Status s = run_visual(options, calibration, poses, &path, &trial); !s) {
      return core::Status::error("trial " + std::to_string(i) + ", VS: " + s.message());
    }
    if (core::Status s = run_kinematic(options, calibration, poses, path, &trial); !s) {
      return core::Status::error("trial " + std::to_string(i) + ", KM: " + s.message());
    }
    vs_trans.insert(vs_trans.end(), trial.vs.trans_mm.begin(), trial.vs.trans_mm.end());
    vs_rot.insert(vs_rot.end(), trial.vs.rot_deg.begin(), trial.vs.rot_deg.end());
    km_trans.insert(km_trans.end(), trial.km.trans_mm.begin(), trial.km.trans_mm.end());
    km_rot.insert(km_rot.end(), trial.km.rot_deg.begin(), trial.km.rot_deg.end());
    if (on_trial) on_trial(trial);
    results->trials.push_back(std::move(trial));
  }
  results->total_vs = error_stats(vs_trans, vs_rot);
  results->total_km = error_stats(km_trans, km_rot);
  core::logger("evaluate")->info("servo evaluation: {} trials, VS {:.3f} mm, KM {:.3f} mm", options.trials,
                                 results->total_vs.trans_mm_mean, results->total_km.trans_mm_mean);
  return core::Status::ok();
}

nlohmann::json servo_results_json(const ServoEvaluationOptions& options, const ServoEvaluationResults& results) {
  nlohmann::json trials = nlohmann::json::array();
  for (const ServoTrialResult& t : results.trials) {
    trials.push_back({{"trial", t.trial},
                      {"waypoints", t.waypoints},
                      {"path_mm", t.path_mm},
                      {"duration_s", t.duration_s},
                      {"vs", run_json(t.vs)},
                      {"km", run_json(t.km)}});
  }
  nlohmann::json out;
  out["trials"] = trials;
  out["total"] = {{"vs", stats_json(results.total_vs)}, {"km", stats_json(results.total_km)}};
  out["scenario"] = options.scenario_file;
  out["seed"] = options.seed;
  out["options"] = {{"pattern", scan::to_string(options.pattern)},
                    {"width_mm", options.width_mm},
                    {"scan_speed_mm_s", options.scan_speed_mm_s},
                    {"approach_speed_mm_s", options.approach_speed_mm_s},
                    {"lead_ms", options.lead_ms},
                    {"gain", options.gain},
                    {"camera_latency_ms", options.camera_latency_ms},
                    {"exposure_ms", options.exposure_ms}};
  out["calibration"] = {{"hand_eye", results.hand_eye_file},
                        {"probe_tip", results.probe_tip_source},
                        {"T_marker_tip_error_mm", results.T_marker_tip_error_mm},
                        {"T_marker_tip_error_deg", results.T_marker_tip_error_deg}};
  out["paper"] = {{"vs", {{"trans_mm_mean", PaperTableII::vs_trans_mm}, {"rot_deg_mean", PaperTableII::vs_rot_deg}}},
                  {"km", {{"trans_mm_mean", PaperTableII::km_trans_mm}, {"rot_deg_mean", PaperTableII::km_rot_deg}}}};
  return out;
}

}  // namespace endoscan::cli
