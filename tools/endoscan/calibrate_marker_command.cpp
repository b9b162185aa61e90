// `endoscan calibrate hand-eye` and `endoscan calibrate probe-tip`: move the robot through an
// automatic pose set, read the tracked marker at each pose, and write config/calib/*.yaml.
#include "commands.hpp"
#include "robot_session.hpp"

#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/marker/hand_eye.hpp"
#include "endoscan/marker/pivot.hpp"
#include "endoscan/marker/pose_set.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

namespace endoscan::cli {
namespace {

constexpr double kMmPerM = 1000.0;

/// What both calibrations take from the command line.
struct MarkerCalibrationOptions {
  std::string out_path;
  marker::PoseSetOptions poses;
  RobotSessionOptions session;
};

void add_common_options(CLI::App* cmd, MarkerCalibrationOptions* o) {
  cmd->add_option("--poses", o->poses.count, "Poses in the automatic set")->check(CLI::Range(4, 200));
  cmd->add_option("--max-tilt-deg", o->poses.max_tilt_deg, "Largest tilt of the tool axis")->check(CLI::Range(5.0, 60.0));
  cmd->add_option("--max-roll-deg", o->poses.max_roll_deg, "Largest roll about the tool axis")->check(CLI::Range(0.0, 90.0));
  cmd->add_option("--seed", o->poses.seed, "Seed of the pose set");
  cmd->add_option("--samples", o->session.samples_per_pose, "Marker poses averaged at each pose")->check(CLI::Range(1, 100));
  cmd->add_option("--settle-s", o->session.settle_s, "Wait after each move before sampling")->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--connect-timeout-s", o->session.connect_timeout_s, "Wait this long for the arm to appear and home")
      ->check(CLI::Range(1.0, 600.0));
}

/// Visits every pose of `targets`, sampling the marker at each; unreachable or unseen poses
/// are skipped with a message. Returns to `home` at the end.
core::Status visit_poses(RobotSession& session, const std::vector<Eigen::Isometry3d>& targets,
                         const Eigen::Isometry3d& home, std::vector<marker::HandEyeSample>* samples) {
  for (std::size_t i = 0; i < targets.size(); ++i) {
    marker::HandEyeSample sample;
    core::Status s = session.move_to(targets[i]);
    if (s) s = session.sample(&sample.T_base_ee, &sample.T_camera_marker);
    if (!s && s.message().find("FAULT") != std::string::npos) return s;
    if (s) samples->push_back(sample);
    std::printf("pose %zu/%zu: %s\n", i + 1, targets.size(),
                s ? ("marker at " + std::to_string(kMmPerM * sample.T_camera_marker.translation().norm()) + " mm").c_str()
                  : ("skipped: " + s.message()).c_str());
    std::fflush(stdout);
  }
  return session.move_to(home);
}

/// Opens the session, enables and homes the arm, and gives the pose the set is centred on.
core::Status start_session(RobotSession& session, const std::string& name, Eigen::Isometry3d* centre) {
  core::Status s = session.open(name);
  if (s) s = session.enable_and_home();
  if (s) s = session.measured_cp(centre);
  return s;
}

int fail(const core::Status& status) {
  std::fprintf(stderr, "error: %s\n", status.message().c_str());
  return 2;
}

int run_hand_eye(const MarkerCalibrationOptions& o) {
  if (core::Status v = marker::validate_pose_set_options(o.poses); !v) return fail(v);
  RobotSession session(o.session);
  Eigen::Isometry3d centre;
  if (core::Status s = start_session(session, "calibrate_hand_eye", &centre); !s) return fail(s);
  std::vector<marker::HandEyeSample> samples;
  if (core::Status s = visit_poses(session, marker::hand_eye_pose_set(centre, o.poses), centre, &samples); !s) return fail(s);
  marker::HandEyeCalibration calibration;
  if (core::Status s = marker::solve_hand_eye(samples, &calibration.result); !s) return fail(s);
  calibration.created = marker::utc_timestamp();
  if (core::Status s = marker::write_hand_eye_calibration(o.out_path, calibration); !s) return fail(s);
  const marker::HandEyeResult& r = calibration.result;
  std::printf("hand-eye (Tsai-Lenz) from %d poses: residual %.3f mm, %.3f deg RMS; T_ee_marker translation "
              "[%.2f, %.2f, %.2f] mm; written to %s\n",
              r.samples, r.residual_trans_mm_rms, r.residual_rot_deg_rms, kMmPerM * r.T_ee_marker.translation().x(),
              kMmPerM * r.T_ee_marker.translation().y(), kMmPerM * r.T_ee_marker.translation().z(), o.out_path.c_str());
  return 0;
}

/// Where the probe tip calibration takes the probe's axis from (see the subcommand's help).
struct ProbeAxisSource {
  std::string axis = "design";
  double face_tilt_deg = 40.0;
  std::string hand_eye_path = "config/calib/hand_eye.yaml";
  double tip_offset_mm = 4.0;
  std::string divot = "auto";  ///< auto, on, off: the simulator's divot under the tip
};

core::Status probe_axis(const ProbeAxisSource& source, Eigen::Matrix3d* R_marker_tip) {
  if (source.axis == "design") {
    *R_marker_tip = marker::adapter_rotation_marker_tip(source.face_tilt_deg * M_PI / 180.0);
    return core::Status::ok();
  }
  marker::HandEyeCalibration hand_eye;
  if (core::Status s = marker::read_hand_eye_calibration(source.hand_eye_path, &hand_eye); !s) {
    return core::Status::error(s.message() + " (run `endoscan calibrate hand-eye` first, or use --axis design)");
  }
  *R_marker_tip = hand_eye.result.T_ee_marker.linear().transpose();  // the probe held along z_E
  return core::Status::ok();
}

/// Seats the tip in the simulator's divot unless --divot off; `*used` says whether it is.
core::Status seat_in_divot(RobotSession& session, const std::string& mode, bool* used) {
  *used = false;
  if (mode == "off") return core::Status::ok();
  if (core::Status s = session.engage_divot(used); !s) return s;
  if (!*used && mode == "on") {
    return core::Status::error("--divot on, but nothing serves /sim/PSM1/divot (the simulator does; on a real robot, "
                               "rest the tip in a divot and use --divot off)");
  }
  std::printf(*used ? "tip seated in the simulator's divot: the arm turns about the true tip\n"
                    : "no divot offered (a real robot): the arm turns about the nominal tip\n");
  return core::Status::ok();
}

/// The pivot's poses, visited with the tip in the divot when there is one; then lifted out.
core::Status pivot_poses(RobotSession& session, const MarkerCalibrationOptions& o, const ProbeAxisSource& source,
                         const Eigen::Isometry3d& centre, std::vector<marker::HandEyeSample>* samples, bool* divot) {
  if (core::Status s = seat_in_divot(session, source.divot, divot); !s) return s;
  const Eigen::Vector3d tip_in_ee(0.0, 0.0, source.tip_offset_mm / kMmPerM);
  core::Status visited = visit_poses(session, marker::pivot_pose_set(centre, tip_in_ee, o.poses), centre, samples);
  if (*divot) {
    const core::Status released = session.release_divot();
    if (visited) visited = released;
  }
  return visited;
}

int run_probe_tip(const MarkerCalibrationOptions& o, const ProbeAxisSource& source) {
  if (core::Status v = marker::validate_pose_set_options(o.poses); !v) return fail(v);
  Eigen::Matrix3d R_marker_tip;
  if (core::Status s = probe_axis(source, &R_marker_tip); !s) return fail(s);
  RobotSession session(o.session);
  Eigen::Isometry3d centre;
  if (core::Status s = start_session(session, "calibrate_probe_tip", &centre); !s) return fail(s);
  std::vector<marker::HandEyeSample> samples;
  bool divot = false;
  if (core::Status s = pivot_poses(session, o, source, centre, &samples, &divot); !s) return fail(s);
  std::vector<Eigen::Isometry3d> marker_poses;
  marker_poses.reserve(samples.size());
  for (const marker::HandEyeSample& sample : samples) marker_poses.push_back(sample.T_camera_marker);
  marker::PivotResult pivot;
  if (core::Status s = marker::solve_pivot(marker_poses, &pivot); !s) return fail(s);
  marker::ProbeTipCalibration calibration;
  calibration.T_marker_tip = marker::probe_tip_transform(R_marker_tip, pivot);
  calibration.method = (divot ? "divot-pivot+" : "pivot+") + source.axis;
  calibration.residual_mm_rms = pivot.residual_mm_rms;
  calibration.samples = pivot.samples;
  calibration.created = marker::utc_timestamp();
  if (core::Status s = marker::write_probe_tip_calibration(o.out_path, calibration); !s) return fail(s);
  const Eigen::Vector3d& p = pivot.tip_in_marker_m;
  std::printf("probe tip (pivot) from %d poses: residual %.3f mm RMS, %.3f mm max; tip in marker [%.2f, %.2f, %.2f] mm; "
              "written to %s\n",
              pivot.samples, pivot.residual_mm_rms, pivot.residual_mm_max, kMmPerM * p.x(), kMmPerM * p.y(), kMmPerM * p.z(),
              o.out_path.c_str());
  return 0;
}

void add_hand_eye_subcommand(CLI::App* calibrate, Action* action) {
  auto o = std::make_shared<MarkerCalibrationOptions>();
  o->out_path = "config/calib/hand_eye.yaml";
  o->poses.max_tilt_deg = 15.0;
  CLI::App* cmd = calibrate->add_subcommand(
      "hand-eye", "T_E^M (Tsai-Lenz): move the arm through a pose set and track the marker (needs the arm and marker_tracker running)");
  cmd->add_option("--out", o->out_path, "Calibration file to write");
  cmd->add_option("--max-offset-mm", o->poses.max_offset_mm, "Largest translation from the start pose")->check(CLI::Range(0.0, 50.0));
  add_common_options(cmd, o.get());
  cmd->callback([o, action] { *action = [o] { return run_hand_eye(*o); }; });
}

void add_probe_tip_subcommand(CLI::App* calibrate, Action* action) {
  auto o = std::make_shared<MarkerCalibrationOptions>();
  auto source = std::make_shared<ProbeAxisSource>();
  o->out_path = "config/calib/probe_tip.yaml";
  CLI::App* cmd = calibrate->add_subcommand(
      "probe-tip",
      "T_M^D: the tip by a pivot (the arm turns the tool about its tip while the marker is tracked; the point fixed "
      "in the camera is the tip), the axis from the adapter's design");
  cmd->add_option("--out", o->out_path, "Calibration file to write");
  cmd->add_option("--axis", source->axis, "Probe axis in M: design (the adapter's bore) or hand-eye (the tool's z_E)")
      ->check(CLI::IsMember({"design", "hand-eye"}));
  cmd->add_option("--face-tilt-deg", source->face_tilt_deg, "The adapter's face tilt (--axis design)")->check(CLI::Range(-60.0, 60.0));
  cmd->add_option("--hand-eye", source->hand_eye_path, "Hand-eye calibration (--axis hand-eye)");
  cmd->add_option("--tip-offset-mm", source->tip_offset_mm, "The tool's nominal tip beyond the end effector along z_E (the point pivoted about)")
      ->check(CLI::Range(0.0, 50.0));
  cmd->add_option("--divot", source->divot,
                  "Pivot with the tip in a divot. The simulator offers one (/sim/PSM1/divot): its true tip is held "
                  "there and move_cp only turns the tool, as a person pivoting it in a divot, so the arm's kinematic "
                  "errors do not move the pivot point. auto: use it when offered; a real dVRK has none, and the arm then "
                  "turns about the nominal tip (--tip-offset-mm), which the arm's kinematic errors move (0.9 mm "
                  "on the sim). on: require it. off: never")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  add_common_options(cmd, o.get());
  cmd->callback([o, source, action] { *action = [o, source] { return run_probe_tip(*o, *source); }; });
}

}  // namespace

void add_calibrate_marker_subcommands(CLI::App* calibrate, Action* action) {
  add_hand_eye_subcommand(calibrate, action);
  add_probe_tip_subcommand(calibrate, action);
}

}  // namespace endoscan::cli
