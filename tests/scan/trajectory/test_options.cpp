// Every option out of range is rejected with a message naming the field.
#include "endoscan/scan/coverage.hpp"
#include "endoscan/scan/global_trajectory.hpp"
#include "endoscan/scan/local_trajectory.hpp"
#include "endoscan/scan/start_pose.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace {

using endoscan::scan::GlobalTrajectoryOptions;
using endoscan::scan::LocalTrajectoryOptions;
using endoscan::scan::Pattern;
using endoscan::scan::StartPoseOptions;

template <class Options>
void expect_rejected(const std::string& field, const std::function<void(Options&)>& spoil) {
  Options options;
  ASSERT_TRUE(endoscan::scan::validate(options).is_ok()) << "defaults must be valid";
  spoil(options);
  const auto status = endoscan::scan::validate(options);
  ASSERT_FALSE(status.is_ok()) << field;
  EXPECT_NE(status.message().find(field), std::string::npos) << status.message();
}

TEST(Options, LocalTrajectory) {
  using O = LocalTrajectoryOptions;
  expect_rejected<O>("pattern", [](O& o) { o.pattern = Pattern::kTransfer; });
  expect_rejected<O>("width_mm", [](O& o) { o.width_mm = 0.1; });
  expect_rejected<O>("width_mm", [](O& o) { o.width_mm = 6.0; });
  expect_rejected<O>("width_mm", [](O& o) { o.width_mm = std::nan(""); });
  expect_rejected<O>("line_spacing_um", [](O& o) { o.line_spacing_um = 0.0; });
  expect_rejected<O>("line_spacing_um", [](O& o) { o.line_spacing_um = 1600.0; });  // > w
  expect_rejected<O>("step_um", [](O& o) { o.step_um = 0.1; });
  expect_rejected<O>("step_um", [](O& o) {  // 5 mm at 1 um rings and 0.5 um steps: too many
    o.width_mm = 5.0;
    o.line_spacing_um = 1.0;
    o.step_um = 0.5;
  });
  expect_rejected<O>("overshoot_mm", [](O& o) { o.overshoot_mm = -0.1; });
}

TEST(Options, GlobalTrajectory) {
  using O = GlobalTrajectoryOptions;
  expect_rejected<O>("step_mm", [](O& o) { o.step_mm = 0.0; });
  expect_rejected<O>("step_deg", [](O& o) { o.step_deg = 90.0; });
  expect_rejected<O>("hover_mm", [](O& o) { o.hover_mm = -1.0; });
}

TEST(Options, StartPose) {
  using O = StartPoseOptions;
  expect_rejected<O>("fit_radius_mm", [](O& o) { o.patch.fit_radius_mm = 0.0; });
  expect_rejected<O>("min_points", [](O& o) { o.patch.min_points = 3; });
  expect_rejected<O>("outlier_threshold_sigma",
                     [](O& o) { o.patch.outlier_threshold_sigma = 1.0; });
  expect_rejected<O>("on_surface_tolerance_mm", [](O& o) { o.on_surface_tolerance_mm = 0.0; });
  expect_rejected<O>("ray_tolerance_mm", [](O& o) { o.ray_tolerance_mm = 20.0; });
  expect_rejected<O>("ray_depth_window_mm", [](O& o) { o.ray_depth_window_mm = 0.0; });
  expect_rejected<O>("max_view_angle_deg", [](O& o) { o.max_view_angle_deg = 95.0; });
  expect_rejected<O>("reference_x", [](O& o) { o.reference_x.setZero(); });
}

TEST(Options, PlannersRefuseBadOptionsToo) {
  LocalTrajectoryOptions local;
  local.width_mm = 0.0;
  std::vector<endoscan::scan::Waypoint> w;
  auto status = endoscan::scan::plan_local_trajectory(Eigen::Isometry3d::Identity(), local, &w);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("width_mm"), std::string::npos);
  EXPECT_TRUE(w.empty());
  GlobalTrajectoryOptions global;
  global.step_mm = -1.0;
  status = endoscan::scan::plan_global_trajectory(Eigen::Isometry3d::Identity(),
                                                  Eigen::Isometry3d::Identity(), global, &w);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("step_mm"), std::string::npos);
  EXPECT_EQ(endoscan::scan::parse_scan_pattern("raster"), Pattern::kRaster);
  EXPECT_EQ(endoscan::scan::parse_scan_pattern("spiral"), Pattern::kSpiral);
  EXPECT_FALSE(endoscan::scan::parse_scan_pattern("zigzag").has_value());
}

}  // namespace
