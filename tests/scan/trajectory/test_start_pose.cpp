// Start poses on synthetic surfaces with known truth: a tilted plane and a kidney-like sphere
// with 0.2 mm noise and 5 % one-sided outliers (z_D = inward normal within 0.5 deg, position within
// 0.05 mm), camera rays through a pixel (including a fold behind the front surface), and the
// errors: off the surface, too few points, normals facing away.
#include "endoscan/scan/start_pose.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace {

using endoscan::scan::CameraRay;
using endoscan::scan::StartPose;
using endoscan::scan::StartPoseOptions;
using endoscan::scan::SurfaceCloud;

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

/// Points on a surface around `centre`: a tangent grid of `spacing_m` over +-half_m mapped onto
/// the surface by `project`, with isotropic Gaussian noise and a fraction of gross outliers.
template <class Project>
SurfaceCloud sample(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double half_m,
                    double spacing_m, double noise_m, double outlier_fraction, unsigned seed,
                    Project project) {
  const Eigen::Vector3d e1 = normal.unitOrthogonal();
  const Eigen::Vector3d e2 = normal.cross(e1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Eigen::Index n = static_cast<Eigen::Index>(2.0 * half_m / spacing_m) + 1;
  SurfaceCloud cloud;
  cloud.points_m.resize(3, n * n);
  cloud.normals.resize(3, n * n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Vector3d true_normal;
      const Eigen::Vector3d p =
          project(centre + (-half_m + static_cast<double>(i) * spacing_m) * e1 +
                      (-half_m + static_cast<double>(j) * spacing_m) * e2,
                  &true_normal);
      Eigen::Vector3d noisy = p + noise_m * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      // Stereo mismatches: 1-3 mm in front of the surface, one-sided so that they bias a fit.
      if (uniform(rng) < outlier_fraction) noisy += (1e-3 + 2e-3 * uniform(rng)) * true_normal;
      cloud.points_m.col(j * n + i) = noisy;
      cloud.normals.col(j * n + i) = true_normal;
    }
  }
  return cloud;
}

struct Plane {
  Eigen::Vector3d point{0.01, -0.005, 0.12};
  Eigen::Vector3d normal = Eigen::Vector3d(0.35, -0.3, -1.0).normalized();  // toward the camera
  Eigen::Vector3d project(const Eigen::Vector3d& p, Eigen::Vector3d* n) const {
    *n = normal;
    return p - (p - point).dot(normal) * normal;
  }
  SurfaceCloud cloud(double noise_m, unsigned seed, double outliers = 0.0) const {
    return sample(point, normal, 6e-3, 0.05e-3, noise_m, outliers, seed,
                  [this](const Eigen::Vector3d& p, Eigen::Vector3d* n) { return project(p, n); });
  }
};

/// Kidney-like: a 25 mm sphere 140 mm in front of the camera, seen off-axis.
struct Sphere {
  Eigen::Vector3d centre{0.01, 0.005, 0.14};
  double radius_m = 0.025;
  Eigen::Vector3d direction = Eigen::Vector3d(0.3, -0.2, -1.0).normalized();
  Eigen::Vector3d target() const { return centre + radius_m * direction; }
  Eigen::Vector3d project(const Eigen::Vector3d& p, Eigen::Vector3d* n) const {
    *n = (p - centre).normalized();
    return centre + radius_m * *n;
  }
  SurfaceCloud cloud(double noise_m, unsigned seed, double outliers = 0.0) const {
    return sample(target(), direction, 6e-3, 0.05e-3, noise_m, outliers, seed,
                  [this](const Eigen::Vector3d& p, Eigen::Vector3d* n) { return project(p, n); });
  }
};

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

StartPose plan_ok(const SurfaceCloud& cloud, const Eigen::Vector3d& target,
                  const StartPoseOptions& options = {}) {
  StartPose pose;
  const auto status = endoscan::scan::plan_start_pose(cloud, target, options, &pose);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return pose;
}

/// The marker as the sim mounts it: 13 mm off the axis on the -y_D side, 15.5 mm back from the
/// tip, its face (+z_M) looking along -y_D turned 40 deg toward -z_D.
Eigen::Isometry3d marker_on_probe() {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = -Eigen::Vector3d::UnitY();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R * Eigen::AngleAxisd(-40.0 / kRadToDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, -0.013, -0.0155);
  return T;
}

/// Angle between the marker's face and the direction from it to the camera, deg.
double marker_view_deg(const Eigen::Isometry3d& T_camera_tip, const Eigen::Isometry3d& T_tip_marker) {
  const Eigen::Isometry3d T_camera_marker = T_camera_tip * T_tip_marker;
  return angle_deg(T_camera_marker.linear().col(2), -T_camera_marker.translation());
}

// Which roll about the normal keeps the marker in the camera's view depends on the scene: the
// planner takes the one that turns its face most directly toward the camera.
TEST(StartPose, FaceMarkerRollsTheMarkerTowardTheCamera) {
  const Plane plane;
  const SurfaceCloud cloud = plane.cloud(0.2e-3, 1, 0.05);
  StartPoseOptions options;
  options.T_tip_marker = marker_on_probe();
  const StartPose pose = plan_ok(cloud, plane.point, options);
  const StartPose plain = plan_ok(cloud, plane.point);
  EXPECT_LT(angle_deg(pose.T_camera_tip.linear().col(2), -plane.normal), 0.5);  // still normal to the surface
  EXPECT_LT((pose.T_camera_tip.translation() - plain.T_camera_tip.translation()).norm(), 1e-12);
  const double chosen_deg = marker_view_deg(pose.T_camera_tip, *options.T_tip_marker);
  EXPECT_NEAR(pose.marker_view_angle_deg, chosen_deg, 1e-9);
  double best_deg = 180.0, worst_deg = 0.0;
  for (int quarter_deg = 0; quarter_deg < 4 * 360; ++quarter_deg) {
    const double roll_rad = 0.25 * quarter_deg / kRadToDeg;
    const Eigen::Isometry3d turned = plain.T_camera_tip * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ());
    best_deg = std::min(best_deg, marker_view_deg(turned, *options.T_tip_marker));
    worst_deg = std::max(worst_deg, marker_view_deg(turned, *options.T_tip_marker));
  }
  EXPECT_LE(chosen_deg, best_deg + 0.5) << "a whole degree of roll from the best";
  EXPECT_GT(worst_deg, 75.0) << "the test needs a roll at which the marker is seen edge-on";
  EXPECT_LT(chosen_deg, 35.0);
  EXPECT_EQ(plain.marker_view_angle_deg, -1.0);
}

TEST(StartPose, NoisyTiltedPlane) {
  const Plane plane;
  const Eigen::Vector3d in_plane = plane.normal.unitOrthogonal();
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const SurfaceCloud cloud = plane.cloud(0.2e-3, seed, 0.05);
    // A target 0.3 mm above the plane and 1 mm aside: the pose lands on the plane below it.
    const Eigen::Vector3d target = plane.point + 1e-3 * in_plane + 0.3e-3 * plane.normal;
    const Eigen::Vector3d truth = plane.point + 1e-3 * in_plane;
    const StartPose pose = plan_ok(cloud, target);
    const Eigen::Matrix3d R = pose.T_camera_tip.linear();
    EXPECT_LT(angle_deg(R.col(2), -plane.normal), 0.5) << "seed " << seed;
    EXPECT_LT((pose.T_camera_tip.translation() - truth).norm(), 0.05e-3) << "seed " << seed;
    EXPECT_TRUE((R.transpose() * R).isIdentity(1e-12));
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_GT(R.col(0).x(), 0.9);  // x_D follows camera +x projected on the plane
  }
}

TEST(StartPose, NoisySphereWithCurvature) {
  const Sphere sphere;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const SurfaceCloud cloud = sphere.cloud(0.2e-3, seed, 0.05);
    const StartPose pose = plan_ok(cloud, sphere.target());
    EXPECT_LT(angle_deg(pose.T_camera_tip.linear().col(2), -sphere.direction), 0.5)
        << "seed " << seed;
    EXPECT_LT((pose.T_camera_tip.translation() - sphere.target()).norm(), 0.05e-3)
        << "seed " << seed;
    EXPECT_LT(angle_deg(pose.normal, sphere.direction), 0.5);
  }
}

TEST(StartPose, PlaneFitAloneSitsBelowACurvedSurface) {
  const Sphere sphere;
  const SurfaceCloud cloud = sphere.cloud(0.0, 1);
  StartPoseOptions plane_only;
  plane_only.patch.curvature_correction = false;
  const StartPose flat = plan_ok(cloud, sphere.target(), plane_only);
  const StartPose quadric = plan_ok(cloud, sphere.target());
  // r^2 / 4R = (3 mm)^2 / 100 mm = 0.09 mm for a plane over the fit radius.
  EXPECT_GT((flat.T_camera_tip.translation() - sphere.target()).norm(), 0.07e-3);
  EXPECT_LT((quadric.T_camera_tip.translation() - sphere.target()).norm(), 0.002e-3);
}

TEST(StartPose, RayThroughAPixelFindsTheSurfacePoint) {
  const Sphere sphere;
  const SurfaceCloud cloud = sphere.cloud(0.2e-3, 7, 0.05);
  const double f = 1000.0, cx = 640.0, cy = 360.0;
  const Eigen::Vector3d p = sphere.target();
  const CameraRay ray =
      CameraRay::from_pixel(f * p.x() / p.z() + cx, f * p.y() / p.z() + cy, f, f, cx, cy);
  StartPose pose;
  const auto status = endoscan::scan::plan_start_pose(cloud, ray, StartPoseOptions{}, &pose);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_LT((pose.T_camera_tip.translation() - p).norm(), 0.05e-3);
  EXPECT_LT(angle_deg(pose.T_camera_tip.linear().col(2), -sphere.direction), 0.5);
}

TEST(StartPose, RayTakesTheFrontSurfaceOfAFold) {
  Plane front;
  Plane back;
  back.point = front.point + 0.02 * Eigen::Vector3d::UnitZ();  // 20 mm behind along the view
  SurfaceCloud a = front.cloud(0.1e-3, 3);
  const SurfaceCloud b = back.cloud(0.1e-3, 4);
  SurfaceCloud both;
  both.points_m.resize(3, a.points_m.cols() + b.points_m.cols());
  both.points_m << a.points_m, b.points_m;
  both.normals.resize(3, both.points_m.cols());
  both.normals << a.normals, b.normals;
  CameraRay ray;
  ray.direction = front.point.normalized();
  StartPose pose;
  ASSERT_TRUE(endoscan::scan::plan_start_pose(both, ray, StartPoseOptions{}, &pose).is_ok());
  EXPECT_LT((pose.T_camera_tip.translation() - front.point).norm(), 0.05e-3);
}

TEST(StartPose, TargetOffTheSurfaceIsAnError) {
  const Plane plane;
  const SurfaceCloud cloud = plane.cloud(0.2e-3, 1);
  StartPose pose;
  auto status = endoscan::scan::plan_start_pose(cloud, plane.point + 5e-3 * plane.normal,
                                                StartPoseOptions{}, &pose);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("off the surface"), std::string::npos) << status.message();
  CameraRay away;
  away.direction = Eigen::Vector3d(-0.5, 0.5, 1.0);  // misses the 12 mm patch
  status = endoscan::scan::plan_start_pose(cloud, away, StartPoseOptions{}, &pose);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("off the surface"), std::string::npos) << status.message();
}

TEST(StartPose, TooFewPointsIsAnError) {
  const Plane plane;
  SurfaceCloud cloud;
  cloud.points_m.resize(3, 5);
  cloud.normals.resize(3, 5);
  for (int i = 0; i < 5; ++i) {
    Eigen::Vector3d n;
    cloud.points_m.col(i) = plane.project(plane.point + 0.3e-3 * i * Eigen::Vector3d::UnitX(), &n);
    cloud.normals.col(i) = n;
  }
  StartPose pose;
  const auto status =
      endoscan::scan::plan_start_pose(cloud, plane.point, StartPoseOptions{}, &pose);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("min_points"), std::string::npos) << status.message();
}

TEST(StartPose, NormalFacingAwayIsAnError) {
  Plane plane;
  plane.normal = -plane.normal;  // the cloud's normals say the surface faces away
  const SurfaceCloud cloud = plane.cloud(0.0, 1);
  StartPose pose;
  const auto status =
      endoscan::scan::plan_start_pose(cloud, plane.point, StartPoseOptions{}, &pose);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("faces away"), std::string::npos) << status.message();
}

TEST(StartPose, ObliqueSurfaceBeyondTheViewLimitIsAnError) {
  const Plane plane;
  StartPoseOptions options;
  options.max_view_angle_deg = 10.0;  // the plane is seen at about 30 deg
  StartPose pose;
  const auto status =
      endoscan::scan::plan_start_pose(plane.cloud(0.0, 1), plane.point, options, &pose);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("max_view_angle_deg"), std::string::npos) << status.message();
}

TEST(StartPose, BadCloudIsAnError) {
  SurfaceCloud cloud;
  StartPose pose;
  EXPECT_FALSE(
      endoscan::scan::plan_start_pose(cloud, Eigen::Vector3d(0, 0, 0.1), {}, &pose).is_ok());
  cloud.points_m = Eigen::Matrix3Xd::Zero(3, 30);
  cloud.normals = Eigen::Matrix3Xd::Zero(3, 29);
  const auto status = endoscan::scan::plan_start_pose(cloud, Eigen::Vector3d(0, 0, 0), {}, &pose);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("normals"), std::string::npos) << status.message();
}

}  // namespace
