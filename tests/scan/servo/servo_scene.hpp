#pragma once
// A synthetic set-up for the servo tests: camera, robot base, end effector, marker and probe
// tip at plausible distances (a PSM seen from 15 cm, the probe 4 cm ahead of the marker), and
// a robot whose kinematics are wrong by a fixed pose error, as a real PSM's are.

#include "endoscan/scan/servo_law.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <random>

namespace servo_test {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

inline Eigen::Isometry3d make_pose(double angle_rad, const Eigen::Vector3d& axis,
                                   const Eigen::Vector3d& translation_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  T.translation() = translation_m;
  return T;
}

/// Translation error in mm and rotation error in degrees between two poses.
struct PoseError {
  double trans_mm = 0.0;
  double rot_deg = 0.0;
};

inline PoseError pose_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  PoseError e;
  e.trans_mm = 1e3 * (a.translation() - b.translation()).norm();
  e.rot_deg = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDegToRad;
  return e;
}

/// The true calibration of the set-up (the servo may be given a wrong one).
inline endoscan::scan::ServoCalibration true_calibration() {
  endoscan::scan::ServoCalibration c;
  c.T_effector_marker = make_pose(0.3, {0.2, 1.0, 0.1}, {0.004, -0.002, -0.015});
  c.T_marker_tip = make_pose(0.15, {1.0, 0.0, 0.3}, {0.001, 0.002, 0.040});
  c.T_base_camera = make_pose(2.4, {0.3, -1.0, 0.5}, {0.05, -0.12, 0.08});
  return c;
}

/// The desired tip poses: a short curved path 0.5 mm apart about 15 cm in front of the
/// camera, with the orientation turning by a few degrees.
inline std::vector<Eigen::Isometry3d> desired_path(int count) {
  std::vector<Eigen::Isometry3d> path;
  for (int i = 0; i < count; ++i) {
    const double a = 0.15 * i;
    const Eigen::Vector3d p(0.01 + 0.003 * std::cos(a), -0.004 + 0.003 * std::sin(a), 0.15);
    path.push_back(make_pose(2.6 + 0.01 * i, {0.1, 1.0, 0.2 + 0.02 * i}, p));
  }
  return path;
}

/// A robot that reaches its commands kinematically (measured_cp = the command) while the end
/// effector truly sits at command · kinematic_error, and a camera that measures the true tip
/// pose with Gaussian noise.
class SyntheticRobot {
 public:
  SyntheticRobot(const endoscan::scan::ServoCalibration& truth, const Eigen::Isometry3d& error,
                 double noise_mm, double noise_deg, unsigned seed)
      : truth_(truth), error_(error), noise_m_(noise_mm * 1e-3),
        noise_rad_(noise_deg * kDegToRad), rng_(seed) {}

  void move_to(const Eigen::Isometry3d& command) { measured_cp_ = command; }
  const Eigen::Isometry3d& measured_cp() const { return measured_cp_; }

  Eigen::Isometry3d true_tip_in_camera() const {
    return truth_.T_base_camera.inverse(Eigen::Isometry) * measured_cp_ * error_ *
           truth_.T_effector_marker * truth_.T_marker_tip;
  }

  Eigen::Isometry3d camera_measurement() {
    Eigen::Isometry3d T = true_tip_in_camera();
    const Eigen::Vector3d dp(gauss_(rng_), gauss_(rng_), gauss_(rng_));
    const Eigen::Vector3d dr(gauss_(rng_), gauss_(rng_), gauss_(rng_));
    T.translation() += noise_m_ * dp;
    if (noise_rad_ > 0.0) {
      const Eigen::Vector3d v = noise_rad_ * dr;
      T.linear() = T.linear() * Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
    }
    return T;
  }

 private:
  endoscan::scan::ServoCalibration truth_;
  Eigen::Isometry3d error_;
  double noise_m_;
  double noise_rad_;
  std::mt19937 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  Eigen::Isometry3d measured_cp_ = Eigen::Isometry3d::Identity();
};

/// 1 mm and 1 degree: the kinematic error of the tests, within a real PSM's range.
inline Eigen::Isometry3d kinematic_error() {
  return make_pose(1.0 * kDegToRad, {0.6, -0.3, 1.0},
                   Eigen::Vector3d(0.6, -0.5, 0.62).normalized() * 1e-3);
}

}  // namespace servo_test
