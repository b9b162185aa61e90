#include "trajectory_planner_component.hpp"

#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/scan/checks.hpp"
#include "surface_msgs.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <utility>

namespace endoscan::scan {
namespace {

using core::Status;
using detail::fixed;
using endoscan_msgs::msg::ScanRequest;
namespace ScanRequest_Constants = endoscan_msgs::msg::ScanRequest_Constants;
using Q = core::QosProfile;
constexpr double kMToMm = 1e3;
/// Limits of a request's width_mm (the paper scans 1-2 mm regions).
constexpr double kMinWidthMm = 0.5;
constexpr double kMaxWidthMm = 5.0;
/// Limits of a request's point_spacing_um (the library's step_um).
constexpr double kMinPointSpacingUm = 0.5;
constexpr double kMaxPointSpacingUm = 500.0;

std::string mm_text(const Eigen::Vector3d& p_m) {
  return "(" + fixed(kMToMm * p_m.x()) + ", " + fixed(kMToMm * p_m.y()) + ", " +
         fixed(kMToMm * p_m.z()) + ") mm";
}

/// "ok: 75 global + 737 local waypoints, start at (...) mm, spiral of 1.50 mm (...)".
std::string ok_text(const LocalTrajectoryOptions& o, std::size_t global, std::size_t local,
                    const StartPose& start, double travel_mm) {
  return "ok: " + std::to_string(global) + " global + " + std::to_string(local) + " local waypoints, start at " +
         mm_text(start.surface_point_m) + ", " + to_string(o.pattern) + " of " + fixed(o.width_mm) +
         " mm (line spacing " + fixed(o.line_spacing_um, 1) + " um, point spacing " + fixed(o.step_um, 1) +
         " um), travel " + fixed(travel_mm, 1) + " mm, view angle " + fixed(start.view_angle_deg, 1) + " deg" +
         (start.marker_view_angle_deg >= 0.0 ? ", marker seen at " + fixed(start.marker_view_angle_deg, 1) + " deg" : "");
}

/// Points with a non-finite coordinate or without a usable normal cannot be fitted: dropped.
SurfaceCloud to_scan_cloud(const stereo::SurfaceCloud& cloud) {
  SurfaceCloud out;
  out.points_m.resize(3, static_cast<Eigen::Index>(cloud.points.size()));
  out.normals.resize(3, static_cast<Eigen::Index>(cloud.points.size()));
  Eigen::Index n = 0;
  for (const stereo::SurfacePoint& p : cloud.points) {
    const Eigen::Vector3d point(p.x, p.y, p.z);
    const Eigen::Vector3d normal(p.normal_x, p.normal_y, p.normal_z);
    if (!point.allFinite() || !normal.allFinite() || normal.norm() < 0.5) continue;
    out.points_m.col(n) = point;
    out.normals.col(n) = normal.normalized();
    ++n;
  }
  out.points_m.conservativeResize(3, n);
  out.normals.conservativeResize(3, n);
  return out;
}

/// The request's pattern field as a library pattern.
Status pattern_of(std::uint8_t pattern, Pattern* out) {
  if (pattern == ScanRequest_Constants::PATTERN_SPIRAL) {
    *out = Pattern::kSpiral;
  } else if (pattern == ScanRequest_Constants::PATTERN_RASTER) {
    *out = Pattern::kRaster;
  } else {
    return Status::error("bad request: pattern = " + std::to_string(pattern) +
                         " is neither PATTERN_SPIRAL (0) nor PATTERN_RASTER (1)");
  }
  return Status::ok();
}

/// A request field that may be 0 (= the planner's default) or a finite positive value.
Status optional_field(const char* field, double value, double default_value, double* out) {
  if (!std::isfinite(value) || value < 0.0) {
    return Status::error(std::string("bad request: ") + field + " = " + fixed(value) +
                         " must be 0 (the planner's default) or positive");
  }
  *out = value == 0.0 ? default_value : value;
  return Status::ok();
}

/// Parses the `standby_pose` parameter: empty, or x y z (m) qx qy qz qw.
std::optional<Eigen::Isometry3d> standby_from(const core::Params& params,
                                              const std::vector<double>& values) {
  if (values.empty()) return std::nullopt;
  Eigen::Isometry3d pose;
  if (Status s = geometry::pose_from_xyz_quaternion(values, &pose); !s) {
    throw core::ParameterError(params.node_name() + ": standby_pose: " + s.message());
  }
  return pose;
}

/// Wraps a library validation failure as a ParameterError naming the keys it is about.
void require(const core::Params& params, const Status& status, const std::string& keys) {
  if (!status) throw core::ParameterError(params.node_name() + ": " + keys + ": " + status.message());
}

}  // namespace

TrajectoryPlannerComponent::TrajectoryPlannerComponent(core::Node& node, const core::Params& params)
    : node_(node), last_summary_(std::chrono::steady_clock::now()) {
  declare_start_options(params);
  declare_trajectory_options(params);
  declare_limits(params);
  const Q latched = Q::latched();
  global_pub_ = node.create_publisher<nav_msgs::msg::Path>("/scan/global_trajectory", latched);
  local_pub_ = node.create_publisher<nav_msgs::msg::Path>("/scan/trajectory", latched);
  result_pub_ = node.create_publisher<crtk_msgs::msg::StringStamped>("/scan/plan_result", Q::default_profile());
  surface_sub_ = node.create_subscription<sensor_msgs::msg::PointCloud2>(
      "/surface/points", latched, [this](const sensor_msgs::msg::PointCloud2& m) { on_surface(m); });
  camera_info_sub_ = node.create_subscription<sensor_msgs::msg::CameraInfo>(
      "/stereo/left/camera_info", latched, [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m); });
  pose_sub_ = node.create_subscription<geometry_msgs::msg::PoseWithCovarianceStamped>(
      "/probe/pose", Q::default_profile().with_depth(1),
      [this](const geometry_msgs::msg::PoseWithCovarianceStamped& m) { on_probe_pose(m); });
  request_sub_ = node.create_subscription<ScanRequest>(
      "/scan/request", Q::default_profile(), [this](const ScanRequest& m) { on_request(m); });
  stats_timer_ = node.create_timer(stats_period_s_, [this] { log_summary(); });
}

void TrajectoryPlannerComponent::declare_start_options(const core::Params& params) {
  SurfacePatchOptions& p = start_options_.patch;
  p.fit_radius_mm = params.declare("fit_radius_mm", p.fit_radius_mm,
                                   "Surface points within this distance of the target are fitted (local quadric), mm",
                                   core::Range{0.2, 20.0});
  p.min_points = params.declare("min_points", p.min_points,
                                "Fewer surface points within fit_radius_mm (after outlier removal): error",
                                core::Range{6, 1e7});
  p.outlier_threshold_sigma = params.declare("outlier_threshold_sigma", p.outlier_threshold_sigma,
                                             "Fit residuals beyond this many robust sigmas are dropped and the fit "
                                             "repeated", core::Range{1.5, 10.0});
  p.curvature_correction = params.declare("curvature_correction", p.curvature_correction,
                                          "Fit a quadric height field (true) rather than a plane, so curvature does "
                                          "not bias the start point");
  StartPoseOptions& s = start_options_;
  s.on_surface_tolerance_mm = params.declare("on_surface_tolerance_mm", s.on_surface_tolerance_mm,
                                             "A 3D target farther than this from every surface point is off the "
                                             "surface, mm", core::Range{0.01, 20.0});
  s.ray_tolerance_mm = params.declare("ray_tolerance_mm", s.ray_tolerance_mm,
                                      "Surface points within this distance of a pixel's ray are its candidate hits, mm",
                                      core::Range{0.01, 10.0});
  s.ray_depth_window_mm = params.declare("ray_depth_window_mm", s.ray_depth_window_mm,
                                         "Candidates this far behind the nearest one along the ray belong to the "
                                         "hit (not a fold behind it), mm", core::Range{0.1, 50.0});
  s.max_view_angle_deg = params.declare("max_view_angle_deg", s.max_view_angle_deg,
                                        "The surface normal at the target must be within this angle of the "
                                        "direction to the camera, deg", core::Range{1.0, 90.0});
  const std::vector<double> x = params.declare("reference_x", std::vector<double>{1.0, 0.0, 0.0},
                                               "Camera-frame direction projected on the tangent plane as x_D (the "
                                               "raster's row direction)", core::Range{-1e3, 1e3});
  if (x.size() != 3) require(params, Status::error("expected 3 numbers [x, y, z]"), "reference_x");
  s.reference_x = Eigen::Vector3d(x[0], x[1], x[2]);
  require(params, validate(start_options_), "reference_x");
  declare_marker_facing(params);
  pixel_on_raw_image_ = params.declare("pixel_on_raw_image", pixel_on_raw_image_,
                                       "A target pixel is on the raw left image (undistorted and rectified "
                                       "through camera_info); false: on the rectified image");
}

// A start pose rolled about the normal so that the marker faces away loses the tracker (and
// so the visual servo) on the way there; which roll keeps it in view depends on the scene.
void TrajectoryPlannerComponent::declare_marker_facing(const core::Params& params) {
  const bool face_marker = params.declare("face_marker", true,
                                          "Roll the start pose about the normal so the marker faces the camera "
                                          "(needs probe_tip_file); false: x_D from reference_x");
  const std::string tip_file = params.declare("probe_tip_file", std::string(ENDOSCAN_SOURCE_DIR) + "/config/calib/probe_tip.yaml",
                                              "Probe-tip calibration T_M^D (endoscan calibrate probe-tip), for face_marker");
  if (!face_marker) return;
  marker::ProbeTipCalibration tip;
  require(params, marker::read_probe_tip_calibration(tip_file, &tip), "probe_tip_file");
  start_options_.T_tip_marker = tip.T_marker_tip.inverse();
}

void TrajectoryPlannerComponent::declare_trajectory_options(const core::Params& params) {
  GlobalTrajectoryOptions& g = global_options_;
  g.step_mm = params.declare("global_step_mm", g.step_mm,
                             "Largest translation between consecutive global waypoints, mm", core::Range{0.01, 50.0});
  g.step_deg = params.declare("global_step_deg", g.step_deg,
                              "Largest rotation between consecutive global waypoints, deg", core::Range{0.01, 45.0});
  g.hover_mm = params.declare("hover_mm", g.hover_mm,
                              "The global trajectory reaches the start pose down the normal from this far above "
                              "it (0: straight), mm", core::Range{0.0, 100.0});
  LocalTrajectoryOptions& l = local_defaults_;
  fov_um_ = params.declare("fov_um", fov_um_, "pCLE field of view; the default line spacing is half of it, um",
                           core::Range{1.0, 5000.0});
  l.width_mm = params.declare("width_mm", l.width_mm,
                              "Default scan width w (raster side, spiral diameter) for a request's width_mm = 0, mm",
                              core::Range{kMinWidthMm, kMaxWidthMm});
  const double spacing_um = params.declare("line_spacing_um", 0.0,
                                           "Default line spacing delta_f for a request's 0 (0: fov_um / 2), um",
                                           core::Range{0.0, 2000.0});
  l.line_spacing_um = spacing_um == 0.0 ? fov_um_ / 2.0 : spacing_um;
  l.step_um = params.declare("point_spacing_um", l.step_um,
                             "Default point spacing delta_l along the path for a request's 0, um",
                             core::Range{kMinPointSpacingUm, kMaxPointSpacingUm});
  l.overshoot_mm = params.declare("overshoot_mm", l.overshoot_mm,
                                  "Raster rows run this far beyond the region on both ends (loading/unloading), mm",
                                  core::Range{0.0, 2.0});
  require(params, validate(local_defaults_), "width_mm, line_spacing_um (or fov_um), point_spacing_um");
}

void TrajectoryPlannerComponent::declare_limits(const core::Params& params) {
  max_travel_mm_ = params.declare("max_travel_mm", max_travel_mm_,
                                  "A start pose farther than this from the probe's current pose is unreachable, mm",
                                  core::Range{1.0, 500.0});
  const std::vector<double> standby = params.declare(
      "standby_pose", std::vector<double>{},
      "T_C^D the global trajectory starts from until a /probe/pose comes: [x, y, z, qx, qy, qz, qw] "
      "(m, camera frame); empty: none");
  standby_pose_ = standby_from(params, standby);
  frame_id_ = params.declare("frame_id", frame_id_, "Frame of the published paths (the left optical frame)");
  if (frame_id_.empty()) require(params, Status::error("must not be empty"), "frame_id");
  stats_period_s_ = params.declare("stats_period_s", stats_period_s_,
                                   "Period of the one-line summary (requests planned, failed), s",
                                   core::Range{0.1, 3600.0});
}

void TrajectoryPlannerComponent::on_surface(const sensor_msgs::msg::PointCloud2& msg) {
  stereo::SurfaceCloud cloud;
  if (Status s = stereo::from_point_cloud2(msg, &cloud); !s) {
    node_.log().error("/surface/points ignored: {}", s.message());
    return;
  }
  if (!msg.header().frame_id().empty() && msg.header().frame_id() != frame_id_) {
    node_.log().warn("/surface/points is in frame '{}', not '{}': planning as if it were", msg.header().frame_id(),
                     frame_id_);
  }
  surface_ = to_scan_cloud(cloud);
  const auto dropped = static_cast<Eigen::Index>(cloud.points.size()) - surface_->points_m.cols();
  node_.log().info("surface: {} points ({} without a finite point or normal dropped)", surface_->points_m.cols(),
                   dropped);
}

void TrajectoryPlannerComponent::on_camera_info(const sensor_msgs::msg::CameraInfo& msg) {
  camera_ = stereo::from_camera_info_msg(msg, "left");
  node_.log().debug("left camera_info: {}x{}, fx' {:.1f} px", camera_->width_px, camera_->height_px, camera_->P(0, 0));
}

void TrajectoryPlannerComponent::on_probe_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg) {
  Eigen::Isometry3d pose;
  if (Status s = geometry::from_pose_msg(msg.pose().pose(), &pose); !s) {
    node_.log().debug("/probe/pose ignored: {}", s.message());
    return;
  }
  probe_pose_ = pose;
}

void TrajectoryPlannerComponent::on_request(const ScanRequest& msg) {
  if (msg.command() != ScanRequest_Constants::COMMAND_START) return;  // not the planner's business
  const auto started = std::chrono::steady_clock::now();
  const std::int64_t stamp_ns = core::from_time_msg(msg.header().stamp());
  Plan plan;
  const Status status = plan_request(msg, &plan);
  if (!status) {
    ++period_.failed;
    period_.last_error = status.message();
    node_.log().warn("scan request (region '{}') not planned: {}", msg.region_id(), status.message());
    publish(stamp_ns, nullptr, "error: " + status.message());
  } else {
    ++period_.planned;
    const std::string result =
        ok_text(plan.local_options, plan.global.size(), plan.local.size(), plan.start, plan.travel_mm);
    node_.log().info("scan request (region '{}') planned: {}", msg.region_id(), result.substr(4));
    publish(stamp_ns, &plan, result);
  }
  const double cost_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  period_.cost_ms_max = std::max(period_.cost_ms_max, cost_ms);
}

Status TrajectoryPlannerComponent::plan_request(const ScanRequest& msg, Plan* out) const {
  Plan plan;
  if (Status s = local_options_for(msg, &plan.local_options); !s) return s;
  if (Status s = check_target(msg); !s) return s;
  if (Status s = check_inputs(msg); !s) return s;
  if (Status s = start_pose_for(msg, &plan.start); !s) return s;
  const Eigen::Isometry3d from = *trajectory_start();  // check_inputs: there is one
  if (Status s = check_travel(from, plan.start, &plan.travel_mm); !s) return s;
  if (Status s = plan_global_trajectory(from, plan.start.T_camera_tip, global_options_, &plan.global); !s) return s;
  if (Status s = plan_local_trajectory(plan.start.T_camera_tip, plan.local_options, &plan.local); !s) return s;
  *out = std::move(plan);
  return Status::ok();
}

Status TrajectoryPlannerComponent::local_options_for(const ScanRequest& msg, LocalTrajectoryOptions* out) const {
  LocalTrajectoryOptions o = local_defaults_;
  if (Status s = pattern_of(msg.pattern(), &o.pattern); !s) return s;
  if (Status s = optional_field("width_mm", msg.width_mm(), local_defaults_.width_mm, &o.width_mm); !s) return s;
  if (o.width_mm < kMinWidthMm || o.width_mm > kMaxWidthMm) {
    return Status::error("bad request: width_mm = " + fixed(o.width_mm) + " is outside " + fixed(kMinWidthMm, 1) +
                         "-" + fixed(kMaxWidthMm, 1) + " mm");
  }
  if (Status s = optional_field("line_spacing_um", msg.line_spacing_um(), local_defaults_.line_spacing_um,
                                &o.line_spacing_um);
      !s) {
    return s;
  }
  if (Status s = optional_field("point_spacing_um", msg.point_spacing_um(), local_defaults_.step_um, &o.step_um); !s) {
    return s;
  }
  if (o.step_um < kMinPointSpacingUm || o.step_um > kMaxPointSpacingUm) {
    return Status::error("bad request: point_spacing_um = " + fixed(o.step_um) + " is outside " +
                         fixed(kMinPointSpacingUm, 1) + "-" + fixed(kMaxPointSpacingUm, 1) + " um");
  }
  // The library names the other fields as the request does (width_mm, line_spacing_um); its
  // step_um is the request's point_spacing_um.
  if (Status s = validate(o); !s) return Status::error("bad request: " + s.message());
  *out = o;
  return Status::ok();
}

Status TrajectoryPlannerComponent::check_target(const ScanRequest& msg) const {
  if (msg.target_mode() == ScanRequest_Constants::TARGET_PIXEL) {
    if (std::isfinite(msg.target_u_px()) && std::isfinite(msg.target_v_px())) return Status::ok();
    return Status::error("bad request: target_u_px, target_v_px = (" + fixed(msg.target_u_px(), 1) + ", " +
                         fixed(msg.target_v_px(), 1) + ") are not finite");
  }
  if (msg.target_mode() != ScanRequest_Constants::TARGET_POINT) {
    return Status::error("bad request: target_mode = " + std::to_string(msg.target_mode()) +
                         " is neither TARGET_PIXEL (0) nor TARGET_POINT (1)");
  }
  const geometry_msgs::msg::Point& p = msg.target_point();
  if (!Eigen::Vector3d(p.x(), p.y(), p.z()).allFinite()) {
    return Status::error("bad request: target_point is not finite");
  }
  const std::string& frame = msg.header().frame_id();
  if (!frame.empty() && frame != frame_id_) {
    return Status::error("bad request: target_point is in frame '" + frame + "'; give it in '" + frame_id_ + "'");
  }
  return Status::ok();
}

Status TrajectoryPlannerComponent::check_inputs(const ScanRequest& msg) const {
  if (!surface_) {
    return Status::error("no surface yet: nothing received on /surface/points; reconstruct the surface first "
                         "(ScanRequest COMMAND_RECONSTRUCT)");
  }
  if (msg.target_mode() == ScanRequest_Constants::TARGET_PIXEL && !camera_) {
    return Status::error("no camera_info yet for a pixel target: nothing received on /stereo/left/camera_info; "
                         "publish it or give the target as a 3D point (TARGET_POINT)");
  }
  if (!trajectory_start()) {
    return Status::error("no probe pose yet: nothing received on /probe/pose and no standby_pose parameter; start "
                         "the pose filter or set standby_pose");
  }
  return Status::ok();
}

Status TrajectoryPlannerComponent::start_pose_for(const ScanRequest& msg, StartPose* out) const {
  if (msg.target_mode() == ScanRequest_Constants::TARGET_POINT) {
    const geometry_msgs::msg::Point& p = msg.target_point();
    const Eigen::Vector3d target_m(p.x(), p.y(), p.z());
    Status s = plan_start_pose(*surface_, target_m, start_options_, out);
    return s ? s : Status::error("target point " + mm_text(target_m) + ": " + s.message());
  }
  CameraRay ray;
  if (Status s = pixel_ray(msg.target_u_px(), msg.target_v_px(), &ray); !s) return s;
  Status s = plan_start_pose(*surface_, ray, start_options_, out);
  if (s) return s;
  return Status::error("the ray through target pixel (" + fixed(msg.target_u_px(), 1) + ", " +
                       fixed(msg.target_v_px(), 1) + ") px: " + s.message());
}

Status TrajectoryPlannerComponent::pixel_ray(double u_px, double v_px, CameraRay* out) const {
  const stereo::CameraCalibration& c = *camera_;
  const double fx = c.P(0, 0), fy = c.P(1, 1);
  if (!(fx > 0.0 && fy > 0.0) || (pixel_on_raw_image_ && !(c.K(0, 0) > 0.0 && c.K(1, 1) > 0.0))) {
    return Status::error("the left camera_info has no usable K and P (focal lengths not positive); check the "
                         "camera driver's calibration");
  }
  if (c.width_px > 0 && c.height_px > 0 &&
      (u_px < -0.5 || v_px < -0.5 || u_px > c.width_px - 0.5 || v_px > c.height_px - 0.5)) {
    return Status::error("bad request: target pixel (" + fixed(u_px, 1) + ", " + fixed(v_px, 1) +
                         ") px is outside the " + std::to_string(c.width_px) + "x" + std::to_string(c.height_px) +
                         " left image");
  }
  cv::Point2d rectified(u_px, v_px);
  if (pixel_on_raw_image_) {
    // Raw pixel -> rectified pixel: undistort through K, D, rotate by R, project with P.
    std::vector<cv::Point2d> raw{rectified}, out_px;
    cv::undistortPoints(raw, out_px, c.K, c.D, c.R, c.P);
    rectified = out_px.front();
  }
  *out = CameraRay::from_pixel(rectified.x, rectified.y, fx, fy, c.P(0, 2), c.P(1, 2));
  return Status::ok();
}

Status TrajectoryPlannerComponent::check_travel(const Eigen::Isometry3d& T_camera_from, const StartPose& start,
                                                double* travel_mm) const {
  *travel_mm = kMToMm * (start.T_camera_tip.translation() - T_camera_from.translation()).norm();
  if (*travel_mm <= max_travel_mm_) return Status::ok();
  return Status::error("unreachable: the start pose at " + mm_text(start.surface_point_m) + " is " +
                       fixed(*travel_mm, 1) + " mm from the probe's " + (probe_pose_ ? "current pose" : "standby_pose") +
                       ", beyond max_travel_mm = " + fixed(max_travel_mm_, 1) +
                       "; move the probe closer or choose a nearer target");
}

std::optional<Eigen::Isometry3d> TrajectoryPlannerComponent::trajectory_start() const {
  return probe_pose_ ? probe_pose_ : standby_pose_;
}

void TrajectoryPlannerComponent::publish(std::int64_t stamp_ns, const Plan* plan, const std::string& result) {
  static const std::vector<Waypoint> kNone;
  global_pub_->publish(to_path(stamp_ns, plan != nullptr ? plan->global : kNone));
  local_pub_->publish(to_path(stamp_ns, plan != nullptr ? plan->local : kNone));
  crtk_msgs::msg::StringStamped msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id_);
  msg.string(result);
  result_pub_->publish(msg);
}

nav_msgs::msg::Path TrajectoryPlannerComponent::to_path(std::int64_t stamp_ns,
                                                        const std::vector<Waypoint>& waypoints) const {
  nav_msgs::msg::Path path;
  path.header().stamp(core::to_time_msg(stamp_ns));
  path.header().frame_id(frame_id_);
  path.poses().reserve(waypoints.size());
  for (const Waypoint& w : waypoints) path.poses().push_back(geometry::to_pose_stamped(w.pose, 0, frame_id_));
  return path;
}

void TrajectoryPlannerComponent::log_summary() {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(now - last_summary_).count();
  last_summary_ = now;
  const PeriodStats p = std::exchange(period_, PeriodStats());
  const Eigen::Index points = surface_ ? surface_->points_m.cols() : 0;
  if (p.planned + p.failed == 0) {
    node_.log().debug("no scan requests in the last {:.1f} s (surface {} points, probe pose {})", elapsed_s, points,
                      probe_pose_ ? "known" : "unknown");
    return;
  }
  node_.log().info("{} scan requests planned, {} failed in the last {:.1f} s (slowest {:.1f} ms); surface {} points",
                   p.planned, p.failed, elapsed_s, p.cost_ms_max, points);
  if (p.failed > 0) node_.log().warn("newest planning error: {}", p.last_error);
}

}  // namespace endoscan::scan
