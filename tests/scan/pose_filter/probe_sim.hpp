#pragma once
/// @file probe_sim.hpp
/// Known truth for the pose filter tests: the probe tip sweeping a sinusoidal raster on a
/// plane tilted against the camera, slowly turning, seen by the camera at 25 Hz and by the
/// mosaic at 80 Hz (in-plane, with drift and an origin error of T_C^I), seeded noise.

#include "endoscan/scan/euler_angles.hpp"
#include "endoscan/scan/kalman_pose_filter.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace endoscan::scan::test {

constexpr double kPi = 3.14159265358979323846;  // EIGEN_PI is a long double
constexpr double kDeg = kPi / 180.0;
constexpr std::int64_t kMs = 1000000;

inline std::int64_t ns(double t_s) { return static_cast<std::int64_t>(std::llround(t_s * 1e9)); }

/// start, start + step, ... below end (counted, not accumulated).
inline std::vector<double> ticks(double start, double end, double step) {
  std::vector<double> out;
  for (int k = 0; start + k * step < end; ++k) out.push_back(start + k * step);
  return out;
}

struct SimConfig {
  double duration_s = 20.0;
  double amplitude_m = 1e-3;        ///< raster half-width
  double sweep_radps = 0.8;         ///< peak speed amplitude * sweep = 0.8 mm/s
  double row_speed_mps = 3e-5;      ///< slow advance across rows
  double yaw_rate_radps = 3.0 * kDeg;
  double yaw0_rad = 10.0 * kDeg;
  double camera_position_sd_m = 5e-5;
  double camera_rotation_sd_rad = 0.3 * kDeg;
  double pcle_sd_m = 2e-6;
  Eigen::Vector2d drift_mps{2.4e-6, 1.8e-6};  ///< 3 um/s
  Eigen::Vector2d origin_error_m{3e-5, -2e-5};  ///< T_C^I's origin as the filter knows it
  std::uint32_t seed = 7;
};

/// A measurement with its arrival time (stamp + latency), for delivery in arrival order.
struct Delivery {
  std::int64_t arrival_ns = 0;
  bool camera = true;
  CameraPoseMeasurement cam;
  PcleShiftMeasurement pcle;
};

class ProbeSim {
 public:
  explicit ProbeSim(const SimConfig& c = {}) : c_(c), rng_(c.seed) {
    plane_ = Eigen::AngleAxisd(30.0 * kDeg, Eigen::Vector3d(1, 1, 0).normalized());
    T_mosaic_.linear() = plane_ * Eigen::AngleAxisd(20.0 * kDeg, Eigen::Vector3d::UnitZ());
    T_mosaic_.translation() = Eigen::Vector3d(0.005, -0.003, 0.10);
  }

  /// The mosaic coordinates of the tip at t.
  Eigen::Vector2d uv(double t) const {
    return {c_.amplitude_m * std::sin(c_.sweep_radps * t), c_.row_speed_mps * t};
  }
  Eigen::Vector3d position(double t) const {
    const Eigen::Vector2d p = uv(t);
    return T_mosaic_ * Eigen::Vector3d(p.x(), p.y(), 0.0);
  }
  Eigen::Quaterniond orientation(double t) const {
    return Eigen::Quaterniond(
        plane_ * Eigen::AngleAxisd(c_.yaw0_rad + c_.yaw_rate_radps * t, Eigen::Vector3d::UnitZ()) *
        Eigen::AngleAxisd(2.0 * kDeg * std::sin(0.5 * t), Eigen::Vector3d::UnitX()));
  }
  Eigen::Vector3d normal() const { return T_mosaic_.linear().col(2); }

  /// The T_C^I the filter is given: the true one with the origin error in-plane.
  Eigen::Isometry3d filter_T_mosaic() const {
    Eigen::Isometry3d T = T_mosaic_;
    T.translation() +=
        T_mosaic_.linear().leftCols<2>() * c_.origin_error_m;
    return T;
  }

  CameraPoseMeasurement camera_at(double t) {
    CameraPoseMeasurement m;
    m.stamp_ns = ns(t);
    m.position_m = position(t) + c_.camera_position_sd_m * gauss3();
    const Eigen::Vector3d w = c_.camera_rotation_sd_rad * gauss3();
    m.orientation = orientation(t) * Eigen::AngleAxisd(w.norm(), w.normalized());
    return m;
  }

  /// The mosaic's x_um, y_um: the true mosaic position (against the true T_C^I), plus drift
  /// and noise, minus the filter's origin error (the mosaic starts where the probe is).
  PcleShiftMeasurement pcle_at(double t) {
    PcleShiftMeasurement m;
    m.stamp_ns = ns(t);
    m.region_id = "r1";
    const Eigen::Vector2d g(gauss(), gauss());
    const Eigen::Vector2d xy = uv(t) + c_.drift_mps * t + c_.pcle_sd_m * g - c_.origin_error_m;
    m.x_um = xy.x() * 1e6;
    m.y_um = xy.y() * 1e6;
    return m;
  }

  /// Camera at 25 Hz (first at 3 ms) with latency, pCLE at 80 Hz on time, in arrival order.
  std::vector<Delivery> deliveries(bool with_pcle, double camera_latency_s) {
    std::vector<Delivery> out;
    for (const double t : ticks(0.003, c_.duration_s, 0.04)) {
      Delivery d;
      d.cam = camera_at(t);
      d.arrival_ns = d.cam.stamp_ns + ns(camera_latency_s);
      out.push_back(d);
    }
    for (const double t : ticks(0.0, with_pcle ? c_.duration_s : 0.0, 0.0125)) {
      Delivery d;
      d.camera = false;
      d.pcle = pcle_at(t);
      d.arrival_ns = d.pcle.stamp_ns;
      out.push_back(d);
    }
    std::stable_sort(out.begin(), out.end(), [](const Delivery& a, const Delivery& b) {
      return a.arrival_ns < b.arrival_ns;
    });
    return out;
  }

  const SimConfig& config() const { return c_; }

 private:
  double gauss() { return normal_(rng_); }
  Eigen::Vector3d gauss3() { return {gauss(), gauss(), gauss()}; }

  SimConfig c_;
  std::mt19937 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Matrix3d plane_;
  Eigen::Isometry3d T_mosaic_ = Eigen::Isometry3d::Identity();
};

inline core::Status deliver(KalmanPoseFilter& f, const Delivery& d) {
  return d.camera ? f.add_camera(d.cam) : f.add_pcle(d.pcle);
}

/// Rotation angle between two orientations, rad.
inline double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

}  // namespace endoscan::scan::test
