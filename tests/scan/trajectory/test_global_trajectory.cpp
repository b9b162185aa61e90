// The global trajectory: standby first, start last, steps within step_mm and step_deg, the
// rotation a slerp (monotone, on one axis), the translation a straight line, and the approach
// pose hover_mm above the start along the outward normal with a straight descent.
#include "endoscan/scan/global_trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

using endoscan::scan::GlobalTrajectoryOptions;
using endoscan::scan::Pattern;
using endoscan::scan::Waypoint;

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

double angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * kRadToDeg;
}

struct Scene {
  Eigen::Isometry3d standby = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  Scene() {
    standby.linear() =
        Eigen::AngleAxisd(0.4, Eigen::Vector3d(1.0, 0.2, 0.0).normalized()).toRotationMatrix();
    standby.translation() = Eigen::Vector3d(0.03, 0.01, 0.07);
    start.linear() =
        Eigen::AngleAxisd(1.1, Eigen::Vector3d(-0.3, 1.0, 0.4).normalized()).toRotationMatrix();
    start.translation() = Eigen::Vector3d(-0.01, 0.004, 0.118);
  }
};

std::vector<Waypoint> plan(const Scene& scene, const GlobalTrajectoryOptions& options) {
  std::vector<Waypoint> w;
  const auto status =
      endoscan::scan::plan_global_trajectory(scene.standby, scene.start, options, &w);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return w;
}

TEST(GlobalTrajectory, StandbyToStartWithinTheStepLimits) {
  const Scene scene;
  // 63 mm and 67 deg to the approach pose: at 0.5 mm / 1 deg the translation sets the number
  // of steps, at 0.5 mm / 0.2 deg the rotation does; the governing limit is reached.
  for (const double step_deg : {1.0, 0.2}) {
    GlobalTrajectoryOptions options;
    options.step_deg = step_deg;
    const std::vector<Waypoint> w = plan(scene, options);
    ASSERT_GE(w.size(), 3u);
    EXPECT_TRUE(w.front().pose.isApprox(scene.standby, 1e-15));
    EXPECT_TRUE(w.back().pose.isApprox(scene.start, 1e-15));
    double max_mm = 0.0;
    double max_deg = 0.0;
    for (std::size_t i = 1; i < w.size(); ++i) {
      EXPECT_EQ(w[i].index, static_cast<int>(i));
      max_mm =
          std::max(max_mm, 1e3 * (w[i].pose.translation() - w[i - 1].pose.translation()).norm());
      max_deg = std::max(max_deg, angle_deg(w[i - 1].pose.linear(), w[i].pose.linear()));
      EXPECT_GT(w[i].arc_length_m, w[i - 1].arc_length_m);
    }
    EXPECT_LE(max_mm, options.step_mm + 1e-9);
    EXPECT_LE(max_deg, options.step_deg + 1e-9);
    if (step_deg == 1.0) {
      EXPECT_GT(max_mm, 0.95 * options.step_mm);
    } else {
      EXPECT_GT(max_deg, 0.95 * options.step_deg);
    }
  }
}

TEST(GlobalTrajectory, RotationIsASlerpAndTranslationALine) {
  const Scene scene;
  GlobalTrajectoryOptions options;
  options.hover_mm = 0.0;
  const std::vector<Waypoint> w = plan(scene, options);
  const Eigen::AngleAxisd total(scene.standby.linear().transpose() * scene.start.linear());
  const Eigen::Vector3d a = scene.standby.translation();
  const Eigen::Vector3d ab = scene.start.translation() - a;
  double previous = -1.0;
  for (const Waypoint& p : w) {
    EXPECT_EQ(p.pattern, Pattern::kTransfer);
    const Eigen::AngleAxisd rel(scene.standby.linear().transpose() * p.pose.linear());
    const double angle = rel.angle() * kRadToDeg;
    EXPECT_GE(angle, previous - 1e-9);  // monotone
    previous = angle;
    if (rel.angle() > 1e-6) {
      EXPECT_LT((rel.axis() - total.axis()).norm(), 1e-6);  // one axis
    }
    // The same fraction of the rotation and of the translation: lerp and slerp in step.
    const double s = ab.dot(p.pose.translation() - a) / ab.squaredNorm();
    EXPECT_NEAR(angle, s * total.angle() * kRadToDeg, 1e-6);
    EXPECT_LT((p.pose.translation() - (a + s * ab)).norm(), 1e-12);
  }
}

TEST(GlobalTrajectory, ApproachHoversAboveTheStartAlongTheNormal) {
  const Scene scene;
  GlobalTrajectoryOptions options;
  options.hover_mm = 5.0;
  const std::vector<Waypoint> w = plan(scene, options);
  const Eigen::Vector3d outward = -scene.start.linear().col(2);  // z_D points into the tissue
  const Eigen::Isometry3d approach = endoscan::scan::approach_pose(scene.start, 5.0);
  EXPECT_LT((approach.translation() - (scene.start.translation() + 5e-3 * outward)).norm(), 1e-15);
  std::size_t first_approach = w.size();
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i].pattern == Pattern::kApproach && first_approach == w.size()) first_approach = i;
  }
  ASSERT_LT(first_approach, w.size());
  EXPECT_TRUE(w[first_approach - 1].pose.isApprox(approach, 1e-12));  // the transfer ends there
  EXPECT_EQ(w.size() - first_approach, 10u);                          // 5 mm in 0.5 mm steps
  for (std::size_t i = first_approach; i < w.size(); ++i) {
    EXPECT_TRUE(w[i].pose.linear().isApprox(scene.start.linear(), 1e-12));
    const Eigen::Vector3d off = w[i].pose.translation() - scene.start.translation();
    EXPECT_LT((off - off.dot(outward) * outward).norm(), 1e-12);  // on the normal
    EXPECT_NEAR(off.dot(outward), 5e-3 * (w.size() - 1 - i) / 10.0, 1e-12);
  }
}

TEST(GlobalTrajectory, IdenticalPosesGiveOneStep) {
  Scene scene;
  scene.standby = scene.start;
  GlobalTrajectoryOptions options;
  options.hover_mm = 0.0;
  const std::vector<Waypoint> w = plan(scene, options);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_TRUE(w.back().pose.isApprox(scene.start, 1e-15));
}

TEST(GlobalTrajectory, RejectsNonRigidPoses) {
  Scene scene;
  scene.start.linear() *= 1.1;
  std::vector<Waypoint> w;
  const auto status = endoscan::scan::plan_global_trajectory(scene.standby, scene.start, {}, &w);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("start pose"), std::string::npos) << status.message();
}

}  // namespace
