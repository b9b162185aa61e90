// Every option and region field out of range is rejected with a message naming it, and a
// rejected configuration changes nothing.
#include "safety_rig.hpp"

#include "endoscan/scan/safety_options.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

namespace {

using namespace safety_test;
using endoscan::scan::BoxPolicy;

template <class T>
void expect_rejected(const std::string& field, const std::function<void(T&)>& spoil) {
  T value;
  ASSERT_TRUE(endoscan::scan::validate(value).is_ok()) << "defaults must be valid";
  spoil(value);
  const auto status = endoscan::scan::validate(value);
  ASSERT_FALSE(status.is_ok()) << field;
  EXPECT_NE(status.message().find(field), std::string::npos) << status.message();
}

TEST(Options, Limits) {
  using O = SafetyOptions;
  const double nan = std::nan("");
  expect_rejected<O>("max_step_mm", [](O& o) { o.max_step_mm = 0.0; });
  expect_rejected<O>("max_step_mm", [&](O& o) { o.max_step_mm = nan; });
  expect_rejected<O>("max_step_mm", [](O& o) { o.max_step_mm = 25.0; });
  expect_rejected<O>("max_step_deg", [](O& o) { o.max_step_deg = 90.0; });
  expect_rejected<O>("max_step_deg", [](O& o) { o.max_step_deg = -1.0; });
  expect_rejected<O>("max_penetration_mm", [](O& o) { o.max_penetration_mm = -0.1; });
  expect_rejected<O>("max_penetration_mm", [](O& o) { o.max_penetration_mm = INFINITY; });
  expect_rejected<O>("outside_box", [](O& o) { o.outside_box = static_cast<BoxPolicy>(7); });
  expect_rejected<O>("T_ee_tip", [&](O& o) { o.T_ee_tip.translation().x() = nan; });
  expect_rejected<O>("T_ee_tip", [](O& o) { o.T_ee_tip.linear() *= 2.0; });
  expect_rejected<O>("T_ee_tip", [](O& o) { o.T_ee_tip.linear()(2, 2) = -1.0; });  // reflection
}

TEST(Options, Timeouts) {
  using O = SafetyOptions;
  expect_rejected<O>("pose_timeout_ms", [](O& o) { o.pose_timeout_ms = 0.0; });
  expect_rejected<O>("tracking_timeout_ms", [](O& o) { o.tracking_timeout_ms = 1e5; });
  expect_rejected<O>("measured_cp_timeout_ms",
                     [](O& o) { o.measured_cp_timeout_ms = std::nan(""); });
  expect_rejected<O>("command_timeout_ms", [](O& o) { o.command_timeout_ms = 0.5; });
}

TEST(Options, Region) {
  using R = SafetyRegion;
  expect_rejected<R>("half_extents_mm.y", [](R& r) { r.half_extents_mm.y() = 0.0; });
  expect_rejected<R>("half_extents_mm.z", [](R& r) { r.half_extents_mm.z() = 600.0; });
  expect_rejected<R>("T_base_box", [](R& r) { r.T_base_box.linear()(0, 0) = std::nan(""); });
  expect_rejected<R>("surface_point_m", [](R& r) { r.surface_point_m.x() = INFINITY; });
  expect_rejected<R>("inward_normal", [](R& r) { r.inward_normal.setZero(); });
}

TEST(Options, RejectedConfigurationChangesNothing) {
  SafetySupervisor safety;
  SafetyOptions options;
  options.max_step_mm = 0.5;
  ASSERT_TRUE(safety.configure(options).is_ok());
  options.max_step_mm = 0.0;
  const auto status = safety.configure(options);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("safety: max_step_mm = 0.000 is outside 0.001-20.000 mm"),
            std::string::npos)
      << status.message();
  EXPECT_DOUBLE_EQ(safety.options().max_step_mm, 0.5);
  SafetyRegion region;
  region.half_extents_mm.x() = -1.0;
  EXPECT_FALSE(safety.set_region(region).is_ok());
}

}  // namespace
