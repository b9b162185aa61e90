#pragma once
/// @file scan_executive_component.hpp
/// The `scan_executive` component: the paper's experiment as a state machine on /scan/status.

#include "endoscan/core/component.hpp"
#include "endoscan/scan/coverage.hpp"
#include "endoscan/scan/timed_path.hpp"
#include "endoscan/scan/waypoint_follower.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::scan {

/// What the executive was configured with (validated in the constructor).
struct ScanExecutiveOptions {
  bool enable_robot = true;            ///< enable and home the PSM at start if it is not
  std::vector<double> standby_pose;    ///< x y z qx qy qz qw (camera frame); empty = where the probe is
  double global_speed_mm_s = 5.0;      ///< standby <-> start pose
  double local_speed_mm_s = 1.0;       ///< along the local pattern, unless the request gives one
  double angular_speed_deg_s = 20.0;
  double approach_standoff_mm = 0.3;   ///< the global trajectory ends this far above the surface
  double retract_mm = 3.0;             ///< straight up the probe axis before returning
  double arrive_tolerance_mm = 0.5;    ///< at a trajectory's end the probe must be this close
  double arrive_timeout_s = 10.0;      ///< ... within this long after the planned end
  double plan_timeout_s = 5.0;
  double contact_timeout_s = 20.0;
  int contact_frames = 5;              ///< valid mosaic shifts in contact_window_s = in contact
  double contact_window_s = 0.25;
  double hold_timeout_s = 1.0;         ///< a servo hold this long stops the scan
  double default_width_mm = 1.5;
  double fov_um = 240.0;
  double status_rate_hz = 10.0;
  double coverage_period_s = 1.0;
  int gap_fill_passes = 2;             ///< after the pattern, revisit its gaps this many times at most
  int gap_fill_max_views = 40;         ///< views per revisit
  double gap_view_radius_um = 80.0;    ///< a revisit counts this much of the view as covered (<= fov/2 - gap_margin_um)
  double gap_view_dwell_s = 0.3;       ///< the probe stays this long at each revisit view
  double gap_margin_um = 40.0;         ///< gaps planned with each frame this much smaller on every side
};

/// A thin DDS shell sequencing the scan (ARCHITECTURE §3): IDLE (enabling and homing the
/// PSM) -> RECONSTRUCTING (until /surface/points) -> STANDBY (holding the standby pose) ->
/// on a ScanRequest START the trajectory_planner's paths -> GLOBAL (camera servoing to just
/// above the start pose) -> LOCAL (the depth servo finds contact, then the pattern is
/// followed with camera + pCLE servoing; coverage from the in-contact tip positions) ->
/// RETURNING (up the probe axis, then to standby) -> DONE, ready for the next region. It
/// drives the visual servo only through timed paths on /servo/path. STOPPED and FAULT say
/// why in /scan/status.message and leave the robot holding: /safety/stop (at once), ABORT
/// (after returning), a plan error (no surface, off the surface, unreachable), no contact,
/// the probe not arriving, the servo holding too long (tracking lost, stale pose), the PSM
/// in FAULT. The mosaic so far is the mosaicker's and is kept.
class ScanExecutiveComponent : public core::Component {
 public:
  ScanExecutiveComponent(core::Node& node, const core::Params& params);
  ~ScanExecutiveComponent() override;
  ScanExecutiveComponent(const ScanExecutiveComponent&) = delete;
  ScanExecutiveComponent& operator=(const ScanExecutiveComponent&) = delete;

 private:
  struct Scan {
    std::string region_id;
    bool raster = false;
    double width_mm = 1.5;
    double speed_mm_s = 1.0;
    bool aborting = false;
    bool scanning = false;  ///< LOCAL: false while seeking contact
    std::int64_t deadline_ns = 0;
    Eigen::Isometry3d T_camera_start = Eigen::Isometry3d::Identity();
    std::vector<Eigen::Vector2d> contact_xy_m;
    double coverage = 0.0;
    std::int64_t last_coverage_ns = 0;
    int gap_fill_passes = 0;  ///< revisits of the gaps started
  };
  /// A request waiting for the planner's answer, then the trajectories of the scan.
  struct Plan {
    std::int64_t request_stamp_ns = -1;  ///< -1: none pending
    std::int64_t deadline_ns = 0;
    Scan scan;  ///< the scan it will start
    std::vector<Eigen::Isometry3d> global;
    std::vector<Eigen::Isometry3d> local;
  };
  /// The planner's newest message on one topic, with the request stamp it answers.
  template <class T>
  struct Answer {
    std::int64_t stamp_ns = -1;
    T value;
  };
  struct Answers {
    Answer<std::vector<Eigen::Isometry3d>> global;
    Answer<std::vector<Eigen::Isometry3d>> local;
    Answer<std::string> result;
  };

  void declare(const core::Params& params);
  void subscribe();
  void on_request(const endoscan_msgs::msg::ScanRequest& msg);
  void start_request(const endoscan_msgs::msg::ScanRequest& msg);
  void on_path(const nav_msgs::msg::Path& msg, bool global);
  void on_plan_result(const crtk_msgs::msg::StringStamped& msg);
  void try_start_global();
  void on_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg);
  void on_operating_state(const crtk_msgs::msg::OperatingState& msg);
  void on_safety_stop(const endoscan_msgs::msg::SafetyStop& msg);
  void on_servo_status(const crtk_msgs::msg::StringStamped& msg);
  void on_shift(const endoscan_msgs::msg::MosaicShift& msg);
  void tick();
  void tick_startup();
  void request_robot_ready();
  void tick_global();
  void tick_local();
  void tick_returning();
  void check_servo_hold();
  void start_contact();
  void start_pattern();
  bool start_gap_fill();
  std::vector<Eigen::Vector2d> gap_views() const;
  void start_return(bool aborting);
  std::vector<Eigen::Isometry3d> way_back(const Eigen::Isometry3d& here) const;
  void finish_region();
  /// Times `poses` at `speed_mm_s`, staying `dwell_s` at each after the first, and sends them.
  bool follow(const std::vector<Eigen::Isometry3d>& poses, double speed_mm_s, double dwell_s = 0.0);
  /// Sends path_ on /servo/path.
  void publish_path();
  void hold(const Eigen::Isometry3d& pose);
  void hold_here();
  bool arrived(std::int64_t now_ns, double* error_mm) const;
  /// The tip position of /probe/pose nearest `stamp_ns`, if one is within kTipMatchNs.
  std::optional<Eigen::Vector3d> tip_at(std::int64_t stamp_ns) const;
  bool in_contact() const;
  void update_coverage(bool force);
  /// What coverage and the gaps' views are computed with: the view, 10 um cells, the scan's region.
  CoverageOptions coverage_options() const;
  RegionShape region_shape() const;
  void enter(const std::string& state, const std::string& message);
  void stop(const std::string& state, const std::string& message);
  void publish_status();
  void send_state_command(const std::string& command);

  core::Node& node_;
  ScanExecutiveOptions options_;
  std::string state_ = "IDLE";
  std::string message_;
  Plan plan_;
  Answers answers_;
  Scan scan_;
  TimedPath path_;  ///< what the servo is following, as sent
  std::optional<Eigen::Isometry3d> pose_;     ///< newest /probe/pose
  std::optional<Eigen::Isometry3d> standby_;  ///< where the probe waits between regions
  /// The global trajectories followed since the probe left standby, in order: the way back
  /// retraces them (see way_back()).
  std::vector<Eigen::Isometry3d> outbound_;
  bool surface_ready_ = false;
  bool robot_ready_ = false;
  bool enable_sent_ = false;
  bool home_sent_ = false;
  std::string robot_state_;
  std::string servo_status_;
  std::int64_t servo_hold_since_ns_ = -1;
  std::deque<std::int64_t> valid_shift_ns_;  ///< receive times of recent valid shifts
  std::deque<std::pair<std::int64_t, Eigen::Vector3d>> recent_tips_;  ///< /probe/pose stamp, tip position (last 1 s)
  int regions_done_ = 0;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::ScanStatus>> status_pub_;
  std::shared_ptr<core::Publisher<nav_msgs::msg::Path>> path_pub_;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::StringStamped>> state_command_pub_;
  std::vector<std::shared_ptr<core::SubscriptionBase>> subscriptions_;
  std::shared_ptr<core::Timer> timer_;
};

}  // namespace endoscan::scan
