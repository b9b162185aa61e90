// The trajectory_planner component in-process on its own Node, fed over DDS from a second node
// with a synthetic surface of known truth (a tilted plane, a kidney-like sphere and a patch whose
// normals face away from the camera, with noise), the left camera_info (distorted, with a
// rectifying rotation) and a 50 Hz /probe/pose. ScanRequests for a 3D point and a pixel land on
// the surface within 0.2 mm with z_D the inward normal within 2 deg; the spiral and raster match
// the paper's formulas and the library; the global path runs from the probe pose to the start
// pose; every error case is answered with two empty paths and an "error:" naming the cause.
#include "child_process.hpp"
#include "surface_msgs.hpp"
#include "trajectory_planner_component.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/geometry/pose_msgs.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace {

using endoscan::test::wait_until;
using Q = endoscan::core::QosProfile;
using endoscan_msgs::msg::ScanRequest;
namespace ScanRequest_Constants = endoscan_msgs::msg::ScanRequest_Constants;
using nav_msgs::msg::Path;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kWaitS = 15.0;
constexpr std::int64_t kStartNs = 1'700'000'000'000'000'000;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

/// A surface sampled on a tangent grid around `centre` (+-half_m, spacing_m), mapped onto the
/// surface by `project` (which also gives the true normal), with Gaussian noise.
using Project = std::function<Eigen::Vector3d(const Eigen::Vector3d&, Eigen::Vector3d*)>;
void add_patch(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double noise_m, unsigned seed,
               const Project& project, endoscan::stereo::SurfaceCloud* cloud) {
  constexpr double kHalfM = 5e-3, kSpacingM = 0.2e-3;
  const Eigen::Vector3d e1 = normal.unitOrthogonal(), e2 = normal.cross(e1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise_m);
  const int n = static_cast<int>(2.0 * kHalfM / kSpacingM) + 1;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d true_normal;
      const Eigen::Vector3d p = project(centre + (-kHalfM + i * kSpacingM) * e1 + (-kHalfM + j * kSpacingM) * e2,
                                        &true_normal) +
                                Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      endoscan::stereo::SurfacePoint s;
      s.x = static_cast<float>(p.x());
      s.y = static_cast<float>(p.y());
      s.z = static_cast<float>(p.z());
      s.normal_x = static_cast<float>(true_normal.x());
      s.normal_y = static_cast<float>(true_normal.y());
      s.normal_z = static_cast<float>(true_normal.z());
      cloud->points.push_back(s);
    }
  }
}

/// A tilted plane to the left of the optical axis, its normal toward the camera.
struct Plane {
  Eigen::Vector3d point{-0.015, 0.0, 0.12};
  Eigen::Vector3d normal = Eigen::Vector3d(0.35, -0.3, -1.0).normalized();
  Eigen::Vector3d project(const Eigen::Vector3d& p, Eigen::Vector3d* n) const {
    *n = normal;
    return p - (p - point).dot(normal) * normal;
  }
};

/// Kidney-like: a 25 mm sphere to the right, seen off-axis.
struct Sphere {
  Eigen::Vector3d centre{0.01, 0.005, 0.14};
  double radius_m = 0.025;
  Eigen::Vector3d direction = Eigen::Vector3d(0.3, -0.2, -1.0).normalized();
  Eigen::Vector3d target() const { return centre + radius_m * direction; }
  Eigen::Vector3d project(const Eigen::Vector3d& p, Eigen::Vector3d* n) const {
    *n = (p - centre).normalized();
    return centre + radius_m * *n;
  }
};

/// A plane below the axis whose normals point away from the camera (+z).
struct AwayPatch {
  Eigen::Vector3d point{0.0, -0.02, 0.13};
  Eigen::Vector3d project(const Eigen::Vector3d& p, Eigen::Vector3d* n) const {
    *n = Eigen::Vector3d::UnitZ();
    return {p.x(), p.y(), point.z()};
  }
};

/// The left camera: distorted raw image (K, D), a 2 deg rectifying rotation R, projection P.
struct Camera {
  double fx = 1000.0, fy = 1000.0, cx = 640.0, cy = 360.0;
  double fx_rect = 950.0, cx_rect = 630.0, cy_rect = 350.0;
  std::vector<double> d{-0.12, 0.03, 0.001, -0.0005, 0.0};
  Eigen::Matrix3d R = Eigen::AngleAxisd(2.0 / kRadToDeg, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).matrix();

  endoscan::stereo::CameraInfoArrays arrays() const {
    endoscan::stereo::CameraInfoArrays a;
    a.width_px = 1280;
    a.height_px = 720;
    a.d = d;
    a.k = {fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0};
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t c = 0; c < 3; ++c) a.r.at(3 * r + c) = R(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    }
    a.p = {fx_rect, 0.0, cx_rect, 0.0, 0.0, fx_rect, cy_rect, 0.0, 0.0, 0.0, 1.0, 0.0};
    return a;
  }
  /// The raw pixel that sees p_rect (a point in the rectified frame, the surface's frame).
  cv::Point2d raw_pixel(const Eigen::Vector3d& p_rect) const {
    const Eigen::Vector3d p_raw = R.transpose() * p_rect;  // x_rect = R x_raw
    std::vector<cv::Point3d> object{{p_raw.x(), p_raw.y(), p_raw.z()}};
    std::vector<cv::Point2d> image;
    const cv::Matx33d K(fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0);
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, d, image);
    return image.front();
  }
};

/// What the component published, filled on the test node's executor thread, by stamp.
struct Answer {
  Path global;
  Path local;
  std::string result;
};
struct Inbox {
  std::mutex mutex;
  std::map<std::int64_t, Path> global, local;
  std::map<std::int64_t, std::string> results;

  std::optional<Answer> get(std::int64_t stamp_ns) {
    std::lock_guard<std::mutex> lock(mutex);
    if (global.count(stamp_ns) == 0 || local.count(stamp_ns) == 0 || results.count(stamp_ns) == 0) return std::nullopt;
    return Answer{global.at(stamp_ns), local.at(stamp_ns), results.at(stamp_ns)};
  }
};

Eigen::Isometry3d pose_of(const geometry_msgs::msg::PoseStamped& msg) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(endoscan::geometry::from_pose_msg(msg.pose(), &pose).is_ok());
  return pose;
}

void expect_same_pose(const Eigen::Isometry3d& got, const Eigen::Isometry3d& want, const std::string& what) {
  EXPECT_LT((got.translation() - want.translation()).norm(), 1e-9) << what;
  EXPECT_LT(Eigen::AngleAxisd(got.linear().transpose() * want.linear()).angle(), 1e-8) << what;
}

class TrajectoryPlannerComponent : public ::testing::Test {
 protected:
  void SetUp() override {
    endoscan::core::ContextOptions options;
    options.domain_id = endoscan::test::random_domain_id();
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "trajectory_planner_test", endoscan::core::Params());
    surface_pub_ = node_->create_publisher<sensor_msgs::msg::PointCloud2>("/surface/points", Q::latched());
    info_pub_ = node_->create_publisher<sensor_msgs::msg::CameraInfo>("/stereo/left/camera_info", Q::latched());
    pose_pub_ = node_->create_publisher<geometry_msgs::msg::PoseWithCovarianceStamped>(
        "/probe/pose", Q::default_profile().with_depth(1));
    request_pub_ = node_->create_publisher<ScanRequest>("/scan/request", Q::default_profile());
    subscribe();
    pose_timer_ = node_->create_timer(0.02, [this] {
      if (!publish_pose_) return;
      pose_pub_->publish(endoscan::geometry::to_pose_with_covariance_stamped(
          probe_pose_, endoscan::geometry::Covariance6d::Identity() * 1e-8, node_->now_ns(), "camera"));
    });
    node_->start();
  }
  void TearDown() override {
    stop_planner();
    if (node_) node_->stop();
    late_sub_.reset();
  }

  std::atomic<std::size_t> late_poses_{0};
  std::atomic<std::int64_t> late_stamp_{0};
  std::shared_ptr<endoscan::core::Subscription<Path>> late_sub_;

  void subscribe() {
    Inbox& in = inbox_;
    const auto stamp = [](const Path& p) { return endoscan::core::from_time_msg(p.header().stamp()); };
    global_sub_ = node_->create_subscription<Path>("/scan/global_trajectory", Q::latched(), [&in, stamp](const Path& m) {
      std::lock_guard<std::mutex> lock(in.mutex);
      in.global[stamp(m)] = m;
    });
    local_sub_ = node_->create_subscription<Path>("/scan/trajectory", Q::latched(), [&in, stamp](const Path& m) {
      std::lock_guard<std::mutex> lock(in.mutex);
      in.local[stamp(m)] = m;
    });
    result_sub_ = node_->create_subscription<crtk_msgs::msg::StringStamped>(
        "/scan/plan_result", Q::default_profile(), [&in](const crtk_msgs::msg::StringStamped& m) {
          std::lock_guard<std::mutex> lock(in.mutex);
          in.results[endoscan::core::from_time_msg(m.header().stamp())] = m.string();
        });
  }

  static endoscan::core::Params planner_params(const std::vector<std::pair<std::string, std::string>>& values) {
    endoscan::core::Params params("trajectory_planner", {});
    params.set("stats_period_s", "1.0", "test");
    for (const auto& [key, value] : values) params.set(key, value, "test");
    return params;
  }

  // The component as the host builds it: its own node on the shared context.
  void start_planner(const std::vector<std::pair<std::string, std::string>>& values = {}) {
    planner_node_ = std::make_unique<endoscan::core::Node>(*context_, "trajectory_planner", planner_params(values));
    component_ = std::make_unique<endoscan::scan::TrajectoryPlannerComponent>(*planner_node_, planner_node_->params());
    planner_node_->params().check_all_declared();
    planner_node_->start();
    ASSERT_TRUE(wait_until([&] {
      return surface_pub_->matched_count() > 0 && info_pub_->matched_count() > 0 && pose_pub_->matched_count() > 0 &&
             request_pub_->matched_count() > 0 && global_sub_->matched_count() > 0 &&
             local_sub_->matched_count() > 0 && result_sub_->matched_count() > 0;
    }, kWaitS));
  }
  void stop_planner() {
    if (planner_node_) planner_node_->stop();
    component_.reset();
    planner_node_.reset();
  }

  static endoscan::stereo::SurfaceCloud surface() {
    endoscan::stereo::SurfaceCloud cloud;
    const Plane plane;
    const Sphere sphere;
    const AwayPatch away;
    add_patch(plane.point, plane.normal, 0.05e-3, 1,
              [&](const Eigen::Vector3d& p, Eigen::Vector3d* n) { return plane.project(p, n); }, &cloud);
    add_patch(sphere.target(), sphere.direction, 0.05e-3, 2,
              [&](const Eigen::Vector3d& p, Eigen::Vector3d* n) { return sphere.project(p, n); }, &cloud);
    add_patch(away.point, Eigen::Vector3d::UnitZ(), 0.05e-3, 3,
              [&](const Eigen::Vector3d& p, Eigen::Vector3d* n) { return away.project(p, n); }, &cloud);
    return cloud;
  }
  void publish_surface() { surface_pub_->publish(endoscan::stereo::to_point_cloud2(surface(), kStartNs, "camera")); }
  void publish_camera_info() {
    info_pub_->publish(endoscan::stereo::to_camera_info_msg(camera_.arrays(), kStartNs, "camera"));
  }

  static ScanRequest point_request(const Eigen::Vector3d& target_m, std::uint8_t pattern) {
    ScanRequest r;
    r.header().frame_id("camera");
    r.region_id("r1");
    r.command(ScanRequest_Constants::COMMAND_START);
    r.target_mode(ScanRequest_Constants::TARGET_POINT);
    r.target_point().x(target_m.x());
    r.target_point().y(target_m.y());
    r.target_point().z(target_m.z());
    r.pattern(pattern);
    return r;
  }
  static ScanRequest pixel_request(const cv::Point2d& px, std::uint8_t pattern) {
    ScanRequest r = point_request(Eigen::Vector3d::Zero(), pattern);
    r.target_mode(ScanRequest_Constants::TARGET_PIXEL);
    r.target_u_px(px.x);
    r.target_v_px(px.y);
    return r;
  }
  /// A target 0.3 mm above the plane and 1 mm aside; plane_truth() is the point below it.
  static Eigen::Vector3d plane_target() {
    const Plane plane;
    return plane_truth() + 0.3e-3 * plane.normal;
  }
  static Eigen::Vector3d plane_truth() {
    const Plane plane;
    return plane.point + 1e-3 * plane.normal.unitOrthogonal();
  }

  /// Sends the request with a fresh stamp and waits for its three answers.
  std::optional<Answer> ask(ScanRequest request) {
    const std::int64_t stamp_ns = kStartNs + ++requests_ * 1'000'000;
    request.header().stamp(endoscan::core::to_time_msg(stamp_ns));
    last_stamp_ns_ = stamp_ns;
    request_pub_->publish(request);
    std::optional<Answer> answer;
    wait_until([&] { return (answer = inbox_.get(stamp_ns)).has_value(); }, kWaitS);
    return answer;
  }
  /// Inputs travel on other topics than the request, so the first request may overtake them:
  /// asks until the answer no longer names any of `pending` (what the test did publish).
  void await_inputs(const ScanRequest& request, const std::vector<std::string>& pending) {
    const bool arrived = wait_until([&] {
      const std::optional<Answer> a = ask(request);
      if (!a) return false;
      for (const std::string& p : pending) {
        if (a->result.find(p) != std::string::npos) return false;
      }
      return true;
    }, kWaitS);
    ASSERT_TRUE(arrived) << "the planner never received its inputs";
  }
  void await_all_inputs() {
    await_inputs(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL),
                 {"no surface yet", "no probe pose yet"});
    await_inputs(pixel_request(camera_.raw_pixel(Sphere().target()), ScanRequest_Constants::PATTERN_SPIRAL),
                 {"no camera_info yet"});
  }

  /// Both paths empty, stamped with the request, and an error naming `cause`.
  void expect_error(const std::optional<Answer>& a, const std::string& cause) {
    ASSERT_TRUE(a) << "no answer to the request";
    EXPECT_EQ(a->result.rfind("error: ", 0), 0U) << a->result;
    EXPECT_NE(a->result.find(cause), std::string::npos) << "'" << a->result << "' does not name " << cause;
    EXPECT_EQ(a->global.poses().size(), 0U) << a->result;
    EXPECT_EQ(a->local.poses().size(), 0U) << a->result;
    expect_stamps(*a);
  }
  void expect_stamps(const Answer& a) {
    for (const Path* p : {&a.global, &a.local}) {
      EXPECT_EQ(endoscan::core::from_time_msg(p->header().stamp()), last_stamp_ns_);
      EXPECT_EQ(p->header().frame_id(), "camera");
      for (const auto& pose : p->poses()) {
        ASSERT_EQ(endoscan::core::from_time_msg(pose.header().stamp()), 0);  // untimed
        ASSERT_EQ(pose.header().frame_id(), "camera");
      }
    }
  }

  /// An ok plan: the global path from `from` to the start pose as the library plans it, the
  /// local path the library's pattern with `local`, starting where the global one ends.
  Eigen::Isometry3d expect_plan(const std::optional<Answer>& a, const Eigen::Isometry3d& from,
                                const endoscan::scan::LocalTrajectoryOptions& local) {
    EXPECT_TRUE(a) << "no answer to the request";
    if (!a) return Eigen::Isometry3d::Identity();
    EXPECT_EQ(a->result.rfind("ok: ", 0), 0U) << a->result;
    expect_stamps(*a);
    EXPECT_FALSE(a->global.poses().empty());
    EXPECT_FALSE(a->local.poses().empty());
    if (a->global.poses().empty() || a->local.poses().empty()) return Eigen::Isometry3d::Identity();
    Eigen::Isometry3d start = pose_of(a->local.poses().front());
    expect_same_pose(pose_of(a->global.poses().front()), from, "first global pose = the probe pose");
    expect_same_pose(pose_of(a->global.poses().back()), start, "last global pose = first local pose");
    std::vector<endoscan::scan::Waypoint> global, planned;
    EXPECT_TRUE(endoscan::scan::plan_global_trajectory(from, start, {}, &global).is_ok());
    EXPECT_TRUE(endoscan::scan::plan_local_trajectory(start, local, &planned).is_ok());
    expect_path(a->global, global, "global");
    expect_path(a->local, planned, "local");
    EXPECT_NE(a->result.find(std::to_string(global.size()) + " global + " + std::to_string(planned.size()) + " local"),
              std::string::npos)
        << a->result;
    return start;
  }
  static void expect_path(const Path& path, const std::vector<endoscan::scan::Waypoint>& want, const char* what) {
    ASSERT_EQ(path.poses().size(), want.size()) << what;
    for (std::size_t i = 0; i < want.size(); ++i) {
      const Eigen::Isometry3d got = pose_of(path.poses()[i]);
      ASSERT_LT((got.translation() - want[i].pose.translation()).norm(), 1e-9) << what << " waypoint " << i;
    }
  }
  /// The largest step between consecutive poses, m.
  static double max_step_m(const Path& path) {
    double step = 0.0;
    for (std::size_t i = 1; i < path.poses().size(); ++i) {
      step = std::max(step, (pose_of(path.poses()[i]).translation() - pose_of(path.poses()[i - 1]).translation()).norm());
    }
    return step;
  }

  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_, planner_node_;
  std::unique_ptr<endoscan::scan::TrajectoryPlannerComponent> component_;
  Inbox inbox_;
  Camera camera_;
  std::atomic<bool> publish_pose_{true};
  Eigen::Isometry3d probe_pose_ =
      Eigen::Translation3d(0.0, 0.0, 0.09) * Eigen::AngleAxisd(10.0 / kRadToDeg, Eigen::Vector3d::UnitX());
  std::int64_t requests_ = 0;
  std::int64_t last_stamp_ns_ = 0;
  std::shared_ptr<endoscan::core::Publisher<sensor_msgs::msg::PointCloud2>> surface_pub_;
  std::shared_ptr<endoscan::core::Publisher<sensor_msgs::msg::CameraInfo>> info_pub_;
  std::shared_ptr<endoscan::core::Publisher<geometry_msgs::msg::PoseWithCovarianceStamped>> pose_pub_;
  std::shared_ptr<endoscan::core::Publisher<ScanRequest>> request_pub_;
  std::shared_ptr<endoscan::core::Subscription<Path>> global_sub_, local_sub_;
  std::shared_ptr<endoscan::core::Subscription<crtk_msgs::msg::StringStamped>> result_sub_;
  std::shared_ptr<endoscan::core::Timer> pose_timer_;
};

TEST_F(TrajectoryPlannerComponent, PointTargetSpiralOnTheTiltedPlane) {
  start_planner();
  publish_surface();
  publish_camera_info();
  await_all_inputs();
  const std::optional<Answer> a = ask(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL));
  endoscan::scan::LocalTrajectoryOptions spiral;  // the defaults: w 1.5 mm, delta_f 120 um, delta_l 20 um
  const Eigen::Isometry3d start = expect_plan(a, probe_pose_, spiral);
  EXPECT_LT((start.translation() - plane_truth()).norm(), 0.2e-3);
  EXPECT_LT(angle_deg(start.linear().col(2), -Plane().normal), 2.0);
  std::cout << "plane, 3D point: start " << 1e3 * (start.translation() - plane_truth()).norm() << " mm from the truth, z_D "
            << angle_deg(start.linear().col(2), -Plane().normal) << " deg from the inward normal\n";
  // The paper's spiral, independently of the library: b = delta_f / 2 pi, l_sp = b/2 (w/2b)^2,
  // K = floor(l_sp / delta_l), theta_k = sqrt(2 k delta_l / b), r_k = b theta_k.
  const double b = 120e-6 / (2.0 * kPi), dl = 20e-6;
  const double l_sp = b / 2.0 * std::pow(1.5e-3 / (2.0 * b), 2.0);
  const auto K = static_cast<std::size_t>(std::floor(l_sp / dl));
  EXPECT_EQ(K, 736U);
  ASSERT_EQ(a->local.poses().size(), K + 1);
  for (const std::size_t k : {std::size_t{1}, std::size_t{10}, std::size_t{300}, K}) {
    const double theta = std::sqrt(2.0 * static_cast<double>(k) * dl / b);
    const Eigen::Vector3d xy = start.inverse() * pose_of(a->local.poses()[k]).translation();
    EXPECT_NEAR(xy.x(), b * theta * std::cos(theta), 1e-9) << "k " << k;
    EXPECT_NEAR(xy.y(), b * theta * std::sin(theta), 1e-9) << "k " << k;
    EXPECT_NEAR(xy.z(), 0.0, 1e-12) << "on the tangent plane";
  }
  EXPECT_LE(max_step_m(a->global), 0.5e-3 + 1e-9);
}

TEST_F(TrajectoryPlannerComponent, PixelTargetRasterOnTheSphere) {
  start_planner();
  publish_surface();
  publish_camera_info();
  await_all_inputs();
  const Sphere sphere;
  ScanRequest request = pixel_request(camera_.raw_pixel(sphere.target()), ScanRequest_Constants::PATTERN_RASTER);
  request.width_mm(1.0);
  request.point_spacing_um(25.0);  // line_spacing_um 0: half the 240 um field of view
  const std::optional<Answer> a = ask(request);
  endoscan::scan::LocalTrajectoryOptions raster;
  raster.pattern = endoscan::scan::Pattern::kRaster;
  raster.width_mm = 1.0;
  raster.line_spacing_um = 120.0;
  raster.step_um = 25.0;
  const Eigen::Isometry3d start = expect_plan(a, probe_pose_, raster);
  EXPECT_LT((start.translation() - sphere.target()).norm(), 0.2e-3);
  EXPECT_LT(angle_deg(start.linear().col(2), -sphere.direction), 2.0);
  std::cout << "sphere, pixel: start " << 1e3 * (start.translation() - sphere.target()).norm() << " mm from the truth, z_D "
            << angle_deg(start.linear().col(2), -sphere.direction) << " deg from the inward normal\n";
  ASSERT_TRUE(a);
  // floor(1000 / 120) + 1 = 9 rows, 120 um apart, centred: y of the row points in the plane.
  std::vector<endoscan::scan::Waypoint> planned;
  ASSERT_TRUE(endoscan::scan::plan_local_trajectory(start, raster, &planned).is_ok());
  int rows = 0;
  for (std::size_t i = 0; i < planned.size(); ++i) {
    if (planned[i].row < 0) continue;
    rows = std::max(rows, planned[i].row + 1);
    const Eigen::Vector3d xy = start.inverse() * pose_of(a->local.poses()[i]).translation();
    ASSERT_NEAR(xy.y(), (planned[i].row - 4) * 120e-6, 1e-9) << "waypoint " << i;
  }
  EXPECT_EQ(rows, 9);
  EXPECT_LE(max_step_m(a->local), 25e-6 + 1e-9);
}

TEST_F(TrajectoryPlannerComponent, PathsAreLatchedForLateSubscribers) {
  start_planner();
  publish_surface();
  await_inputs(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL),
               {"no surface yet", "no probe pose yet"});
  const std::optional<Answer> a = ask(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL));
  ASSERT_TRUE(a);
  // Members, not locals: the executor may still be in the callback when the test body ends.
  std::atomic<std::size_t>& late_poses = late_poses_;
  std::atomic<std::int64_t>& late_stamp = late_stamp_;
  late_sub_ = node_->create_subscription<Path>("/scan/trajectory", Q::latched(), [this](const Path& m) {
    late_stamp_ = endoscan::core::from_time_msg(m.header().stamp());
    late_poses_ = m.poses().size();
  });
  ASSERT_TRUE(wait_until([&] { return late_stamp.load() == last_stamp_ns_; }, kWaitS));
  EXPECT_EQ(late_poses.load(), a->local.poses().size());
}

TEST_F(TrajectoryPlannerComponent, StandbyPoseParameterBeforeAnyProbePose) {
  publish_pose_ = false;
  start_planner({{"standby_pose", "[0.005, 0.002, 0.1, 0.0, 0.0, 0.0, 1.0]"}});
  publish_surface();
  await_inputs(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL), {"no surface yet"});
  const std::optional<Answer> a = ask(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL));
  const Eigen::Isometry3d standby(Eigen::Translation3d(0.005, 0.002, 0.1));
  expect_plan(a, standby, endoscan::scan::LocalTrajectoryOptions{});
}

TEST_F(TrajectoryPlannerComponent, NoSurfaceYet) {
  start_planner();
  publish_camera_info();
  expect_error(ask(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL)), "no surface yet");
}

TEST_F(TrajectoryPlannerComponent, PixelTargetWithoutCameraInfo) {
  start_planner();
  publish_surface();
  await_inputs(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL),
               {"no surface yet", "no probe pose yet"});
  expect_error(ask(pixel_request(camera_.raw_pixel(Sphere().target()), ScanRequest_Constants::PATTERN_SPIRAL)),
               "no camera_info yet");
}

TEST_F(TrajectoryPlannerComponent, NoProbePose) {
  publish_pose_ = false;
  start_planner();
  publish_surface();
  await_inputs(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL), {"no surface yet"});
  expect_error(ask(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL)), "no probe pose yet");
}

TEST_F(TrajectoryPlannerComponent, SurfaceErrors) {
  start_planner();
  publish_surface();
  publish_camera_info();
  await_all_inputs();
  // 5 mm above the plane: off the surface (on_surface_tolerance_mm 1).
  expect_error(ask(point_request(plane_truth() + 5e-3 * Plane().normal, ScanRequest_Constants::PATTERN_SPIRAL)),
               "off the surface");
  // The top-left corner of the image sees nothing of the surface: the ray misses.
  const std::optional<Answer> miss = ask(pixel_request({20.0, 20.0}, ScanRequest_Constants::PATTERN_SPIRAL));
  expect_error(miss, "the ray through target pixel (20.0, 20.0) px");
  if (miss) {
    EXPECT_NE(miss->result.find("no surface point within ray_tolerance_mm"), std::string::npos);
  }
  expect_error(ask(point_request(AwayPatch().point, ScanRequest_Constants::PATTERN_SPIRAL)), "faces away");
  expect_error(ask(pixel_request({1400.0, 100.0}, ScanRequest_Constants::PATTERN_SPIRAL)), "outside the 1280x720");
}

TEST_F(TrajectoryPlannerComponent, UnreachableStartPose) {
  start_planner({{"max_travel_mm", "20.0"}});  // the plane target is ~34 mm from the probe
  publish_surface();
  await_inputs(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL),
               {"no surface yet", "no probe pose yet"});
  const std::optional<Answer> a = ask(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL));
  expect_error(a, "unreachable");
  if (a) {
    EXPECT_NE(a->result.find("max_travel_mm = 20.0"), std::string::npos) << a->result;
  }
}

TEST_F(TrajectoryPlannerComponent, BadRequestFields) {
  start_planner();
  publish_surface();
  publish_camera_info();
  await_all_inputs();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<std::function<void(ScanRequest*)>, std::string>> cases = {
      {[&](ScanRequest* r) { r->target_point().y(nan); }, "target_point is not finite"},
      {[&](ScanRequest* r) { r->header().frame_id("PSM1_base"); }, "frame 'PSM1_base'"},
      {[&](ScanRequest* r) {
         r->target_mode(ScanRequest_Constants::TARGET_PIXEL);
         r->target_u_px(nan);
       }, "target_u_px"},
      {[](ScanRequest* r) { r->target_mode(7); }, "target_mode = 7"},
      {[](ScanRequest* r) { r->pattern(5); }, "pattern = 5"},
      {[&](ScanRequest* r) { r->width_mm(nan); }, "width_mm"},
      {[](ScanRequest* r) { r->width_mm(0.3); }, "width_mm = 0.30 is outside 0.5-5.0 mm"},
      {[](ScanRequest* r) { r->width_mm(6.0); }, "width_mm = 6.00 is outside"},
      {[](ScanRequest* r) { r->line_spacing_um(-5.0); }, "line_spacing_um"},
      {[](ScanRequest* r) { r->line_spacing_um(1800.0); }, "line_spacing_um"},  // beyond w = 1.5 mm
      {[](ScanRequest* r) { r->point_spacing_um(0.1); }, "point_spacing_um = 0.10 is outside"},
  };
  for (const auto& [mutate, cause] : cases) {
    ScanRequest r = point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL);
    mutate(&r);
    const std::optional<Answer> a = ask(r);
    expect_error(a, "bad request: ");
    if (a) {
      EXPECT_NE(a->result.find(cause), std::string::npos) << a->result << " does not name " << cause;
    }
  }
}

TEST_F(TrajectoryPlannerComponent, OtherCommandsAreNotAnswered) {
  start_planner();
  ScanRequest r = point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL);
  r.command(ScanRequest_Constants::COMMAND_ABORT);
  r.header().stamp(endoscan::core::to_time_msg(kStartNs - 1));
  request_pub_->publish(r);
  // A START sent after it is answered; the ABORT, sent first on the same reliable topic, never.
  const std::optional<Answer> a = ask(point_request(plane_target(), ScanRequest_Constants::PATTERN_SPIRAL));
  ASSERT_TRUE(a);
  std::lock_guard<std::mutex> lock(inbox_.mutex);
  EXPECT_EQ(inbox_.results.count(kStartNs - 1), 0U);
}

TEST_F(TrajectoryPlannerComponent, ParametersAreValidatedNamingTheKey) {
  const std::vector<std::pair<std::pair<std::string, std::string>, std::string>> cases = {
      {{"standby_pose", "[0.0, 0.0, 0.1]"}, "standby_pose: expected 7 numbers"},
      {{"standby_pose", "[0.0, 0.0, 0.1, 0.0, 0.0, 0.5, 0.5]"}, "standby_pose"},
      {{"line_spacing_um", "1600.0"}, "line_spacing_um"},  // beyond the 1.5 mm default width
      {{"max_travel_mm", "0.5"}, "max_travel_mm"},
      {{"width_mm", "0.3"}, "width_mm"},
      {{"reference_x", "[0.0, 0.0, 0.0]"}, "reference_x"},
      {{"fit_radius_mm", "50.0"}, "fit_radius_mm"},
      {{"probe_tip_file", "/nonexistent/probe_tip.yaml"}, "probe_tip_file"},
  };
  for (const auto& [value, key] : cases) {
    endoscan::core::Node node(*context_, "trajectory_planner", planner_params({value}));
    try {
      endoscan::scan::TrajectoryPlannerComponent component(node, node.params());
      ADD_FAILURE() << value.first << " = " << value.second << " was accepted";
    } catch (const endoscan::core::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST_F(TrajectoryPlannerComponent, ConfigFileHoldsEveryParameterAtItsDefault) {
  const std::string path =
      (std::filesystem::path(__FILE__).parent_path() / "../../../config/scan/trajectory_planner.yaml").string();
  const auto files = endoscan::core::ParameterFiles::load({path});
  endoscan::core::Node node(*context_, "trajectory_planner", files.for_node("trajectory_planner"));
  const endoscan::scan::TrajectoryPlannerComponent component(node, node.params());
  EXPECT_NO_THROW(node.params().check_all_declared());
  std::size_t from_file = 0;
  for (const auto& d : node.params().declarations()) {
    if (d.key == "use_sim_time" || d.key.rfind("qos_overrides", 0) == 0) continue;
    if (d.key == "probe_tip_file") continue;  // its default is this source tree's, no file can hold it
    EXPECT_NE(d.source, "default") << d.key << " is missing from " << path;
    EXPECT_EQ(d.value, d.default_value) << d.key;
    from_file += d.source == "default" ? 0 : 1;
  }
  EXPECT_EQ(from_file, 23U);
}

}  // namespace
