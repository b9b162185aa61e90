// SurfaceBuilder on exact disparity maps of known shapes: points and normals against the
// analytic surface.
#include "endoscan/stereo/surface_builder.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <cmath>
#include <functional>
#include <random>

namespace endoscan::stereo {
namespace {

constexpr double kF = 835.0, kCx = 360.0, kCy = 288.0, kBaseline = 0.005;
constexpr double kDegPerRad = 180.0 / M_PI;

/// Exact disparity of a surface given as depth along each pixel's ray.
cv::Mat disparity_of(const std::function<double(double, double)>& depth_along_ray,
                     double noise_px = 0.0) {
  std::mt19937 random(3);
  std::normal_distribution<double> noise(0.0, noise_px > 0.0 ? noise_px : 1.0);
  cv::Mat disparity(576, 720, CV_32F, cv::Scalar(0));
  for (int v = 0; v < disparity.rows; ++v) {
    for (int u = 0; u < disparity.cols; ++u) {
      const double z = depth_along_ray((u - kCx) / kF, (v - kCy) / kF);
      if (z <= 0.0) continue;
      disparity.at<float>(v, u) = static_cast<float>(kF * kBaseline / z + (noise_px > 0 ? noise(random) * noise_px : 0.0));
    }
  }
  return disparity;
}

/// The plane n.p = d with n = (0, sin t, -cos t) tilted by t about x, 70 mm away on the axis.
double tilted_plane_depth(double x, double y, double tilt_rad) {
  const cv::Vec3d n(0.0, std::sin(tilt_rad), -std::cos(tilt_rad));
  const double d = n.dot(cv::Vec3d(0.0, 0.0, 0.07));
  return d / n.dot(cv::Vec3d(x, y, 1.0));
}

SurfaceCloud build(const cv::Mat& disparity, const SurfaceOptions& options = {}) {
  const cv::Mat colour(disparity.size(), CV_8UC3, cv::Scalar(10, 20, 30));
  SurfaceCloud cloud;
  const SurfaceBuilder builder(options);
  const core::Status status = builder.build(disparity, colour, make_q_matrix(kF, kCx, kCy, kCx, kBaseline), &cloud);
  EXPECT_TRUE(status) << status.message();
  return cloud;
}

double angle_deg(const cv::Vec3d& a, const cv::Vec3d& b) {
  return std::acos(std::clamp(a.dot(b) / (cv::norm(a) * cv::norm(b)), -1.0, 1.0)) * kDegPerRad;
}

TEST(SurfaceBuilder, PlanePointsAndNormalsMatchTheAnalyticPlane) {
  const double tilt = 20.0 / kDegPerRad;
  const SurfaceCloud cloud = build(disparity_of([&](double x, double y) { return tilted_plane_depth(x, y, tilt); }));
  ASSERT_GT(cloud.points.size(), 24000U);  // every 4th pixel of 720x576, less the border
  const cv::Vec3d toward_camera(0.0, std::sin(tilt), -std::cos(tilt));  // the plane's n
  double worst_z_m = 0.0, worst_angle = 0.0;
  for (const SurfacePoint& p : cloud.points) {
    worst_z_m = std::max(worst_z_m, std::abs(p.z - tilted_plane_depth(p.x / p.z, p.y / p.z, tilt)));
    worst_angle = std::max(worst_angle, angle_deg({p.normal_x, p.normal_y, p.normal_z}, toward_camera));
    EXPECT_EQ(p.r, 30);
    EXPECT_EQ(p.b, 10);
  }
  EXPECT_LT(worst_z_m, 1e-5);
  EXPECT_LT(worst_angle, 0.5);
}

TEST(SurfaceBuilder, SphereNormalsAreRadialAndFaceTheCamera) {
  const cv::Vec3d centre(0.0, 0.0, 0.09);
  const double radius = 0.03;
  const auto sphere_depth = [&](double x, double y) {
    const cv::Vec3d ray(x, y, 1.0);  // z(t) = t along this ray; solve |t ray - c| = r
    const double a = ray.dot(ray), b = -2.0 * ray.dot(centre), c = centre.dot(centre) - radius * radius;
    const double disc = b * b - 4 * a * c;
    return disc < 0 ? -1.0 : (-b - std::sqrt(disc)) / (2 * a);
  };
  const SurfaceCloud cloud = build(disparity_of(sphere_depth));
  ASSERT_GT(cloud.points.size(), 10000U);
  int facing_away = 0;
  double sum_angle = 0.0;
  for (const SurfacePoint& p : cloud.points) {
    const cv::Vec3d point(p.x, p.y, p.z), normal(p.normal_x, p.normal_y, p.normal_z);
    if (normal.dot(-point) <= 0.0) ++facing_away;
    sum_angle += angle_deg(normal, point - centre);
  }
  EXPECT_EQ(facing_away, 0);
  EXPECT_LT(sum_angle / static_cast<double>(cloud.points.size()), 1.0);
}

TEST(SurfaceBuilder, DisparityNoiseLeavesNormalsWithinAFewDegrees) {
  const SurfaceCloud cloud = build(disparity_of([](double x, double y) { return tilted_plane_depth(x, y, 0.0); }, 0.1));
  std::vector<double> angles;
  for (const SurfacePoint& p : cloud.points) angles.push_back(angle_deg({p.normal_x, p.normal_y, p.normal_z}, {0, 0, -1}));
  std::nth_element(angles.begin(), angles.begin() + static_cast<std::ptrdiff_t>(angles.size() / 2), angles.end());
  EXPECT_LT(angles[angles.size() / 2], 5.0);
}

TEST(SurfaceBuilder, InvalidAndOutOfRangePixelsGiveNoPoints) {
  cv::Mat disparity = disparity_of([](double x, double y) { return tilted_plane_depth(x, y, 0.0); });
  disparity(cv::Rect(0, 0, 360, 576)).setTo(0.0F);  // left half invalid
  SurfaceOptions options;
  options.stride_px = 1;
  options.normal_radius_m = 0.0005;  // ~100 neighbours at full density
  const SurfaceCloud all = build(disparity, options);
  for (const SurfacePoint& p : all.points) ASSERT_GE(p.u_px, 360);
  options.depth_max_m = 0.05;  // the plane is at 70 mm
  EXPECT_TRUE(build(disparity, options).points.empty());
}

TEST(SurfaceBuilder, QMatrixEqualsOpenCvStereoRectify) {
  const cv::Matx33d K(kF, 0, kCx, 0, kF, kCy, 0, 0, 1);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K, cv::Mat(), K, cv::Mat(), {720, 576}, cv::Matx33d::eye(), cv::Vec3d(-kBaseline, 0, 0),
                    R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY);
  const cv::Matx44d ours = make_q_matrix(P1.at<double>(0, 0), P1.at<double>(0, 2), P1.at<double>(1, 2),
                                         P2.at<double>(0, 2), kBaseline);
  EXPECT_LT(cv::norm(cv::Mat(ours) - Q, cv::NORM_INF), 1e-9) << Q;
}

TEST(SurfaceBuilder, RejectsBadInputWithAMessage) {
  const SurfaceBuilder builder;
  SurfaceCloud cloud;
  const cv::Matx44d Q = make_q_matrix(kF, kCx, kCy, kCx, kBaseline);
  const cv::Mat colour(576, 720, CV_8UC3);
  EXPECT_FALSE(builder.build(cv::Mat(), colour, Q, &cloud));
  EXPECT_FALSE(builder.build(cv::Mat(576, 720, CV_16S), colour, Q, &cloud));
  const core::Status mismatch = builder.build(cv::Mat(100, 100, CV_32F), colour, Q, &cloud);
  EXPECT_NE(mismatch.message().find("size"), std::string::npos);
  SurfaceOptions bad;
  bad.stride_px = 0;
  EXPECT_NE(SurfaceBuilder::validate(bad).message().find("stride_px"), std::string::npos);
  bad = {};
  bad.normal_radius_m = -1;
  EXPECT_NE(SurfaceBuilder::validate(bad).message().find("normal_radius_m"), std::string::npos);
}

}  // namespace
}  // namespace endoscan::stereo
