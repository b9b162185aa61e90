#pragma once
/// @file safety_rig.hpp
/// A supervisor with an enabled, homed PSM and fresh inputs, and an explicit clock.

#include "endoscan/scan/safety_supervisor.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>

namespace safety_test {

using endoscan::scan::SafetyAction;
using endoscan::scan::SafetyDecision;
using endoscan::scan::SafetyOptions;
using endoscan::scan::SafetyReason;
using endoscan::scan::SafetyRegion;
using endoscan::scan::SafetySupervisor;
using endoscan::scan::ServoCommand;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kMm = 1e-3;
constexpr std::int64_t kMsNs = 1'000'000;

/// T with the given translation (mm) and rotation (angle deg about axis).
inline Eigen::Isometry3d pose_mm(double x_mm, double y_mm, double z_mm,
                                 double angle_deg = 0.0,
                                 const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_deg * kDeg, axis.normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x_mm, y_mm, z_mm) * kMm;
  return T;
}

inline double angle_deg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() / kDeg; }

/// The supervisor, the measured pose the PSM reports, and now.
struct Rig {
  explicit Rig(const SafetyOptions& options = SafetyOptions(),
               const Eigen::Isometry3d& measured_pose = pose_mm(100.0, 20.0, -80.0))
      : measured(measured_pose) {
    EXPECT_TRUE(safety.configure(options).is_ok());
    safety.feed_robot_state("ENABLED", true, false);
    fresh();
  }

  /// Every watchdog input stamped now.
  void fresh() {
    safety.feed_pose(now_ns);
    safety.feed_tracking(true, now_ns);
    EXPECT_TRUE(safety.feed_measured_cp(measured, now_ns).is_ok());
  }
  void advance_ms(double ms) { now_ns += std::llround(ms * static_cast<double>(kMsNs)); }
  SafetyDecision send(const Eigen::Isometry3d& T) { return safety.check({now_ns, T}, now_ns); }

  SafetySupervisor safety;
  Eigen::Isometry3d measured;
  std::int64_t now_ns = 1'000 * kMsNs;
};

}  // namespace safety_test
