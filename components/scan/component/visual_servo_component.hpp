#pragma once
/// @file visual_servo_component.hpp
/// The `visual_servo` component: /servo/path + /probe/pose + /PSM1/measured_cp -> /PSM1/servo_cp,
/// every command through the safety supervisor.

#include "endoscan/core/component.hpp"
#include "endoscan/scan/camera_correction.hpp"
#include "endoscan/scan/safety_supervisor.hpp"
#include "endoscan/scan/servo_law.hpp"
#include "endoscan/scan/timed_path.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace endoscan::scan {

class DepthServoShell;

/// A thin DDS shell around ServoLaw, CameraCorrection and SafetySupervisor. A timer at
/// rate_hz samples the timed path the scan executive publishes on /servo/path (lerp + slerp
/// between the poses bracketing now), computes T_B^E* from it, the calibration and the
/// camera's low-passed correction of the kinematics (newest /probe/pose against
/// /PSM1/measured_cp; kinematics only in mode km) and sends it on /PSM1/servo_cp only when
/// the supervisor lets it: bounded step, the workspace box around the path, the penetration
/// limit below its deepest pose, fresh pose, measured_cp and tracking, the PSM ENABLED and
/// homed, no /safety/stop. An empty path sends nothing. While the executive is in LOCAL the
/// correction along the probe axis comes from the pCLE images instead of the camera (depth
/// servo), so contact holds despite the surface's reconstruction offset. The supervisor's
/// decision goes out on /servo/status (crtk_msgs/StringStamped) when it changes and once a
/// second: "pass", "clamp: <reason>", "hold: <reason>" or "stop: <reason>", which the
/// executive turns into a stop reason. A latched stop clears on the next new path once every
/// /safety/stop source has released it and the PSM is out of FAULT.
class VisualServoComponent : public core::Component {
 public:
  VisualServoComponent(core::Node& node, const core::Params& params);
  ~VisualServoComponent() override;
  VisualServoComponent(const VisualServoComponent&) = delete;
  VisualServoComponent& operator=(const VisualServoComponent&) = delete;

 private:
  void declare_law(const core::Params& params);
  void declare_safety(const core::Params& params);
  void subscribe();
  void on_path(const nav_msgs::msg::Path& msg);
  void set_region_from_path();
  void on_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg);
  void on_measured_cp(const geometry_msgs::msg::PoseStamped& msg);
  void feed_depth_measurement(const Eigen::Isometry3d& T_base_ee, std::int64_t stamp_ns);
  void on_operating_state(const crtk_msgs::msg::OperatingState& msg);
  void on_safety_stop(const endoscan_msgs::msg::SafetyStop& msg);
  void on_scan_status(const endoscan_msgs::msg::ScanStatus& msg);
  void on_marker_status(const endoscan_msgs::msg::MarkerStatus& msg);
  void on_pcle_image(const sensor_msgs::msg::Image& msg);
  void step();
  std::optional<Eigen::Isometry3d> candidate(const Eigen::Isometry3d& desired, std::int64_t now_ns);
  Eigen::Isometry3d visual_command(const Eigen::Isometry3d& desired);
  void report(const SafetyDecision& decision, std::int64_t now_ns);
  void log_summary();
  double correction_time_constant_s() const { return correction_time_constant_; }

  core::Node& node_;
  ServoLaw law_;
  SafetySupervisor supervisor_;
  TimedPath path_;
  CameraCorrection correction_;
  double correction_time_constant_ = 0.2;
  double contact_time_constant_s_ = 0.3;
  double depth_offset_m_ = 0.0;  ///< the depth servo's increments since LOCAL began
  std::optional<Eigen::Isometry3d> depth_reference_;  ///< kinematic tip T_C^D when LOCAL began
  std::unique_ptr<DepthServoShell> depth_;
  Eigen::Isometry3d T_base_camera_ = Eigen::Isometry3d::Identity();
  double box_margin_mm_ = 5.0;
  double rate_hz_ = 100.0;
  double stats_period_s_ = 10.0;
  std::int64_t path_stamp_ns_ = -1;  ///< header stamp of the path being followed
  std::optional<Eigen::Isometry3d> pose_;         ///< newest /probe/pose, T_C^D
  std::optional<Eigen::Isometry3d> measured_cp_;  ///< newest /PSM1/measured_cp, T_B^E
  bool local_phase_ = false;                      ///< the executive is in LOCAL
  std::string last_report_;  ///< action and reason of the last /servo/status
  std::int64_t last_report_ns_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t bad_inputs_ = 0;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseStamped>> servo_cp_pub_;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::StringStamped>> status_pub_;
  std::shared_ptr<core::Subscription<nav_msgs::msg::Path>> path_sub_;
  std::shared_ptr<core::Subscription<geometry_msgs::msg::PoseWithCovarianceStamped>> pose_sub_;
  std::shared_ptr<core::Subscription<geometry_msgs::msg::PoseStamped>> measured_sub_;
  std::shared_ptr<core::Subscription<crtk_msgs::msg::OperatingState>> state_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::SafetyStop>> stop_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::ScanStatus>> scan_status_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::MarkerStatus>> marker_sub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::Image>> pcle_sub_;
  std::shared_ptr<core::Timer> control_timer_, stats_timer_;
};

}  // namespace endoscan::scan
