#pragma once
/// @file robot_session.hpp
/// What the calibration commands need of a running system: the PSM's CRTK topics and the
/// marker tracker's output.

#include "endoscan/core/context.hpp"
#include "endoscan/core/node.hpp"
#include "endoscan/core/status.hpp"

#include <Eigen/Geometry>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace endoscan::cli {

/// How long to wait for things and how much to average at a calibration pose. Defaults suit
/// the sim and a dVRK at 25 Hz camera rate.
struct RobotSessionOptions {
  double connect_timeout_s = 30.0;  ///< for /PSM1/operating_state and enable + home
  double move_timeout_s = 20.0;     ///< for one move_cp to finish
  double settle_s = 0.4;            ///< after a move, before sampling (servo lag, backlash)
  int samples_per_pose = 5;         ///< marker poses averaged at each pose
  double sample_timeout_s = 3.0;    ///< for those poses to arrive
  double divot_discovery_s = 3.0;   ///< for the simulator's /sim/PSM1/divot (none on a real dVRK)
};

/// A participant with one node that commands the PSM over its CRTK topics (state_command,
/// move_cp) and listens to measured_cp, operating_state, /probe/marker_pose and
/// /probe/marker_status. The same calls drive the simulator and a real dVRK: it sends only what
/// a dVRK accepts, and waits for the arm as the dVRK reports it (is_busy, FAULT). Only
/// `engage_divot` / `release_divot` use the simulator's own /sim/PSM1/divot topics.
class RobotSession {
 public:
  explicit RobotSession(RobotSessionOptions options);
  ~RobotSession();
  RobotSession(const RobotSession&) = delete;
  RobotSession& operator=(const RobotSession&) = delete;

  core::Status open(const std::string& name);
  /// Enables and homes the arm unless it already is ENABLED and homed.
  core::Status enable_and_home();
  /// move_cp to `T_base_ee`, then waits until the arm reports it has finished.
  core::Status move_to(const Eigen::Isometry3d& T_base_ee);
  /// After settle_s, the mean of samples_per_pose marker poses and of measured_cp over the
  /// same time. Fails, with the tracker's own reason, when the marker is not tracked.
  core::Status sample(Eigen::Isometry3d* T_base_ee, Eigen::Isometry3d* T_camera_marker);
  /// Seats the tip in the simulator's divot (see PsmSim::engage_divot) and waits until the sim
  /// says it is. `*offered` false, and OK, when nothing subscribes to /sim/PSM1/divot within
  /// divot_discovery_s (a real dVRK).
  core::Status engage_divot(bool* offered);
  /// Lifts the tip out of the divot and waits until the sim says it is out.
  core::Status release_divot();
  /// The newest measured_cp; error if none has arrived.
  core::Status measured_cp(Eigen::Isometry3d* T_base_ee) const;

 private:
  struct State;
  void subscribe();
  core::Status wait_for(const std::string& what, double timeout_s, const std::function<bool()>& done) const;
  core::Status send_state_command(const std::string& command);
  core::Status set_divot(bool engaged);

  RobotSessionOptions options_;
  std::unique_ptr<State> state_;
  std::unique_ptr<core::Context> context_;
  std::unique_ptr<core::Node> node_;
};

/// The mean of rigid poses that lie close together (translation mean, normalised sum of
/// sign-aligned quaternions); empty input gives the identity.
Eigen::Isometry3d mean_pose(const std::vector<Eigen::Isometry3d>& poses);

}  // namespace endoscan::cli
