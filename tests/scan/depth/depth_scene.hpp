#pragma once
/// @file depth_scene.hpp
/// The simulated endomicroscope over the kidney phantom (config/sim/kidney_phantom.yaml: dome
/// 8 mm, ripple 0.25 mm, fibrous lens-tissue texture, seed 1) for the depth-servo tests: a
/// probe whose tip moves along a straight line and along its own axis z_D.

#include "endoscan/sim/micro_texture.hpp"
#include "endoscan/sim/pcle_renderer.hpp"
#include "endoscan/sim/surface.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>

namespace depth_test {

using endoscan::sim::Pose;
using endoscan::sim::Vec3;

/// The phantom's surface in its own tissue frame (the renderer works there).
inline endoscan::sim::Surface phantom_surface(bool flat = false) {
  endoscan::sim::SurfaceConfig config;  // defaults = the kidney phantom's shape
  config.flat = flat;
  config.ripple_amplitude = 0.00025;
  config.seed = 1;
  return endoscan::sim::Surface(config, Pose::Identity());
}

inline endoscan::sim::MicroTexture phantom_texture() {
  endoscan::sim::MicroTextureConfig config;
  config.kind = endoscan::sim::TextureKind::fibrous;
  config.seed = 1;
  return endoscan::sim::MicroTexture(config);
}

/// The printed grid phantom (config/sim/grid_phantom.yaml): black ink lines every 1 mm, 0.1 mm
/// wide, on fibrous paper, a 0.2 mm hole in each square's centre; lines at multiples of 1 mm
/// of the tissue frame, holes at (i + 0.5, j + 0.5) mm.
inline endoscan::sim::MicroTexture grid_texture() {
  endoscan::sim::MicroTextureConfig config;
  config.kind = endoscan::sim::TextureKind::grid;
  config.seed = 1;
  return endoscan::sim::MicroTexture(config);
}

/// A probe over the surface: at lateral position `s_m` along `direction` (the tangent plane at
/// the start point), `depth_m` along z_D from a reference point `standoff_m` above the
/// surface at the start (positive depth = deeper). z_D is the start normal tilted by
/// `tilt_rad` about the line direction, as a reconstruction's normal error would tilt it.
class ProbeLine {
 public:
  ProbeLine(const endoscan::sim::Surface& surface, double x_m, double y_m, double tilt_rad,
            double standoff_m, double heading_rad = 0.0)
      : start_(x_m, y_m, surface.height(x_m, y_m)), standoff_m_(standoff_m) {
    const Vec3 n = surface.normal(x_m, y_m);
    const Vec3 guess(std::cos(heading_rad), std::sin(heading_rad), 0.0);
    direction_ = (guess - guess.dot(n) * n).normalized();
    const Eigen::AngleAxisd tilt(tilt_rad, direction_);
    axis_ = (tilt * -n).normalized();
    rotation_.col(2) = axis_;
    rotation_.col(0) = direction_.cross(axis_).cross(axis_).normalized() * -1.0;
    rotation_.col(1) = axis_.cross(rotation_.col(0));
  }

  Pose pose(double s_m, double depth_m) const {
    Pose T = Pose::Identity();
    T.linear() = rotation_;
    T.translation() = start_ + s_m * direction_ + (depth_m - standoff_m_) * axis_;
    return T;
  }
  /// Tip velocity in the tissue frame (metres per second) for the given rates.
  Vec3 velocity(double lateral_mps, double depth_mps) const {
    return lateral_mps * direction_ + depth_mps * axis_;
  }

 private:
  Vec3 start_;
  double standoff_m_;
  Vec3 direction_ = Vec3::UnitX();
  Vec3 axis_ = -Vec3::UnitZ();
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
};

}  // namespace depth_test
