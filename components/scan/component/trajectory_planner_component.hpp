#pragma once
/// @file trajectory_planner_component.hpp
/// The `trajectory_planner` component: /scan/request (COMMAND_START) -> /scan/global_trajectory,
/// /scan/trajectory, /scan/plan_result.

#include "endoscan/core/component.hpp"
#include "endoscan/scan/global_trajectory.hpp"
#include "endoscan/scan/local_trajectory.hpp"
#include "endoscan/scan/start_pose.hpp"
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <Eigen/Geometry>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::scan {

/// A thin DDS shell around the trajectory library. It keeps the newest /surface/points (as a
/// SurfaceCloud), /stereo/left/camera_info and /probe/pose, and answers every ScanRequest
/// COMMAND_START on the executor thread with exactly three messages, all stamped with the
/// request's stamp: /scan/global_trajectory (the probe's current pose, or the standby_pose
/// parameter before any /probe/pose, to the start pose: lerp + slerp, then down the normal),
/// /scan/trajectory (the request's spiral or raster on the tangent plane, its first pose the
/// start pose) and /scan/plan_result ("ok: ..." or "error: ..."). A request that cannot be
/// planned (bad fields, an input missing, the target off the surface or facing away, a start
/// pose beyond max_travel_mm) gets both paths EMPTY, so that an executive never follows an
/// earlier plan by mistake. A pixel target is a pixel of the raw left image by default: it is
/// undistorted and rectified through camera_info's K, D, R, P, and its ray through the
/// rectified left camera (the surface's frame) meets the surface. With face_marker (the
/// default) the start pose's roll about the normal turns the marker's face toward the camera,
/// from the probe-tip calibration's T_M^D. Other commands are ignored.
class TrajectoryPlannerComponent : public core::Component {
 public:
  TrajectoryPlannerComponent(core::Node& node, const core::Params& params);

 private:
  /// One planned request.
  struct Plan {
    StartPose start;
    LocalTrajectoryOptions local_options;
    std::vector<Waypoint> global;
    std::vector<Waypoint> local;
    double travel_mm = 0.0;  ///< from the global trajectory's first pose to the start pose
  };
  /// Counts since the last summary line.
  struct PeriodStats {
    std::uint64_t planned = 0;
    std::uint64_t failed = 0;
    double cost_ms_max = 0.0;
    std::string last_error;
  };

  void declare_start_options(const core::Params& params);
  void declare_marker_facing(const core::Params& params);
  void declare_trajectory_options(const core::Params& params);
  void declare_limits(const core::Params& params);
  void on_surface(const sensor_msgs::msg::PointCloud2& msg);
  void on_camera_info(const sensor_msgs::msg::CameraInfo& msg);
  void on_probe_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg);
  void on_request(const endoscan_msgs::msg::ScanRequest& msg);
  core::Status plan_request(const endoscan_msgs::msg::ScanRequest& msg, Plan* out) const;
  core::Status local_options_for(const endoscan_msgs::msg::ScanRequest& msg,
                                 LocalTrajectoryOptions* out) const;
  core::Status check_target(const endoscan_msgs::msg::ScanRequest& msg) const;
  core::Status check_inputs(const endoscan_msgs::msg::ScanRequest& msg) const;
  core::Status start_pose_for(const endoscan_msgs::msg::ScanRequest& msg, StartPose* out) const;
  core::Status pixel_ray(double u_px, double v_px, CameraRay* out) const;
  core::Status check_travel(const Eigen::Isometry3d& T_camera_from, const StartPose& start,
                            double* travel_mm) const;
  std::optional<Eigen::Isometry3d> trajectory_start() const;
  void publish(std::int64_t stamp_ns, const Plan* plan, const std::string& result);
  nav_msgs::msg::Path to_path(std::int64_t stamp_ns, const std::vector<Waypoint>& waypoints) const;
  void log_summary();

  core::Node& node_;
  StartPoseOptions start_options_;
  GlobalTrajectoryOptions global_options_;
  LocalTrajectoryOptions local_defaults_;  ///< a request's 0 fields take these
  double fov_um_ = 240.0;
  double max_travel_mm_ = 60.0;
  bool pixel_on_raw_image_ = true;
  std::string frame_id_ = "camera";
  double stats_period_s_ = 10.0;
  std::optional<Eigen::Isometry3d> standby_pose_;  ///< T_C^D from the parameters, if given
  std::optional<SurfaceCloud> surface_;
  std::optional<stereo::CameraCalibration> camera_;
  std::optional<Eigen::Isometry3d> probe_pose_;    ///< newest /probe/pose, T_C^D
  PeriodStats period_;
  std::chrono::steady_clock::time_point last_summary_;
  std::shared_ptr<core::Publisher<nav_msgs::msg::Path>> global_pub_;
  std::shared_ptr<core::Publisher<nav_msgs::msg::Path>> local_pub_;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::StringStamped>> result_pub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::PointCloud2>> surface_sub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::CameraInfo>> camera_info_sub_;
  std::shared_ptr<core::Subscription<geometry_msgs::msg::PoseWithCovarianceStamped>> pose_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::ScanRequest>> request_sub_;
  std::shared_ptr<core::Timer> stats_timer_;
};

}  // namespace endoscan::scan
