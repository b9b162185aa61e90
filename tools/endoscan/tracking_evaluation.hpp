#pragma once
/// @file tracking_evaluation.hpp
/// `endoscan evaluate tracking`: the marker tracker's pose error against the simulator's truth
/// while the instrument moves as it does in a scan, mono and stereo on the same frames. Also
/// the simulated bench (world, homed arm, exact calibration, marker) and the scan workspace
/// that `endoscan evaluate hand-eye` shares.
///
/// The motion: from the centre pose (the homed wrist, the marker facing the camera about 43 mm
/// away on its optical axis) the arm is driven by servo_cp at 100 Hz through a loop of legs.
/// Each leg goes to a random pose of the scan workspace (a 16 x 16 x 8 mm box of the camera's
/// axes, the wrist rolled and tilted by up to +-15 deg) 10-20 mm from the previous one, at 5-15 mm/s (rotation at most
/// 30 deg/s; lerp + slerp with 0.2 s ramps at each end), then draws a small raster there (three
/// 3 mm strokes 1 mm apart at 8 mm/s). The world steps at 400 Hz as the simulator does; the
/// camera renders at 25 Hz with motion blur, its shutter opening `exposure_ms` before the
/// frame's pose. The truth is world.T_camera_marker() at that pose.

#include "endoscan/core/status.hpp"
#include "endoscan/marker/marker.hpp"
#include "endoscan/sim/world.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace endoscan::cli {

/// Where both evaluations move the instrument, around the centre pose (SimBench). Offsets run
/// along the camera's axes, as a scan moves across the view: defaults +-8 mm across the view
/// (x_C, y_C), +-4 mm in depth (z_C), the wrist rolled about z_E and tilted about x_E and y_E
/// by up to 15 deg each. The marker then stays in the image (its plate is 10 x 8 mm, the view
/// about 37 x 30 mm at its 43 mm).
struct ScanWorkspace {
  double half_width_mm = 8.0;
  double half_depth_mm = 4.0;
  double max_wrist_deg = 15.0;
};

/// The simulated bench the evaluations run on: the scenario's world with its arm enabled and
/// homed, the laparoscope's exact calibration (what a perfect Zhang calibration would give),
/// the marker the scenario renders, read from its file as the tracker would, and the centre
/// pose the evaluations move around: the homed wrist orientation (the marker faces the camera
/// about 43 mm away) moved across the view until the marker sits on the optical axis (homed,
/// it is near the image's lower right corner).
struct SimBench {
  std::unique_ptr<sim::World> world;
  stereo::StereoCalibration calibration;
  std::unique_ptr<marker::Marker> marker;
  Eigen::Isometry3d T_base_ee_home = Eigen::Isometry3d::Identity();    ///< nominal, after homing
  Eigen::Isometry3d T_base_ee_centre = Eigen::Isometry3d::Identity();  ///< nominal
  Eigen::Matrix3d R_base_camera = Eigen::Matrix3d::Identity();         ///< the truth's
};

/// A random pose of the workspace around the bench's centre pose; deterministic for the
/// generator's state (uses its raw output, which std::mt19937 defines portably).
Eigen::Isometry3d workspace_pose(const SimBench& bench, const ScanWorkspace& workspace, std::mt19937& random);

/// Loads the scenario file (errors name the file and key), builds its world, homes the arm and
/// moves it to the centre pose. Fails if the arm does not come up ENABLED and homed within 30
/// simulated seconds or refuses the move.
core::Status open_sim_bench(const std::string& scenario_file, SimBench* bench);

/// Steps the world at 100 Hz until the arm's move_cp (or homing) is over, then for
/// `settle_s` more; an error if the arm faults or is still busy after `timeout_s`.
core::Status wait_until_still(sim::World& world, double settle_s, double timeout_s = 30.0);

/// What to evaluate. Defaults: 250 camera frames (10 s at 25 Hz), a 10 ms exposure, path seed 1,
/// the default workspace.
struct TrackingEvaluationOptions {
  std::string scenario_file;
  int frames = 250;          ///< in [10, 10000]
  double exposure_ms = 10.0; ///< in [0, 40]; rounded to the 2.5 ms world step
  std::uint32_t seed = 1;    ///< the scan path's waypoints
  ScanWorkspace workspace;
};

/// One tracker configuration's figures over the run. Errors are over every valid pose (also
/// those on frames where fewer than 5 dots were truly visible); the detection rate counts the
/// valid poses on frames with at least 5 dots truly visible in the left image, over those frames.
struct TrackingModeResult {
  std::string mode;             ///< "mono" or "stereo"
  int frames = 0;
  int frames_with_marker = 0;   ///< >= 5 dots truly visible in the left image
  int valid_poses = 0;
  int valid_with_marker = 0;    ///< valid poses on frames_with_marker
  double detection_rate = 0.0;  ///< valid_with_marker / frames_with_marker
  int wrong_poses = 0;          ///< valid poses more than 3 mm or 5 deg off
  double trans_mm_mean = 0.0, trans_mm_median = 0.0, trans_mm_p95 = 0.0, trans_mm_max = 0.0;
  double rot_deg_mean = 0.0, rot_deg_median = 0.0, rot_deg_p95 = 0.0, rot_deg_max = 0.0;
  double ms_per_frame = 0.0;    ///< median of detect + track + pnp
  double ms_p95 = 0.0;
  double reprojection_rms_px = 0.0;  ///< median over valid poses
};

/// Both configurations on the same frames, which of them the tracker uses by default, and how
/// the instrument moved.
struct TrackingResults {
  TrackingModeResult mono;
  TrackingModeResult stereo;
  bool default_is_stereo = false;
  double path_mm = 0.0;           ///< end-effector path length (setpoints)
  double max_speed_mm_s = 0.0;    ///< of the true marker centre between frames
  double max_wrist_deg = 0.0;     ///< largest rotation of a setpoint from the centre pose
  double truth_image_motion_px = 0.0;  ///< largest dot displacement between frames (truth)

  const TrackingModeResult& by_default() const { return default_is_stereo ? stereo : mono; }
};

/// Runs the scan motion on the scenario's world and both trackers on every frame (see the
/// file comment). Errors: bad options, a scenario that does not load, the arm faulting.
core::Status evaluate_tracking(const TrackingEvaluationOptions& options, TrackingResults* results);

/// The results as `--json` writes them: the default configuration's trans_mm_mean,
/// rot_deg_mean, detection_rate, ms_per_frame and wrong_poses at the top, then `mono` and
/// `stereo` objects with every figure, and the motion.
nlohmann::json tracking_results_json(const TrackingEvaluationOptions& options, const TrackingResults& results);

}  // namespace endoscan::cli
