#pragma once
/// @file phantom_cloud.hpp
/// The simulator's kidney phantom (dome, seed 1) sampled as the stereo surface would be, for
/// the fusion tests: points 0.2 mm apart over a square, with the shape's normals.

#include "endoscan/sim/surface.hpp"
#include "endoscan/stereo/surface_cloud.hpp"

#include <cmath>

namespace endoscan::test {

inline endoscan::sim::Surface kidney_dome() {
  endoscan::sim::SurfaceConfig config;
  config.seed = 1;
  return endoscan::sim::Surface(config, endoscan::sim::Pose::Identity());
}

/// Samples of `surface` over [-half_m, half_m]^2, 0.2 mm apart.
inline endoscan::stereo::SurfaceCloud sampled_surface(const endoscan::sim::Surface& surface, double half_m) {
  endoscan::stereo::SurfaceCloud cloud;
  const auto n = static_cast<int>(std::lround(half_m / 0.2e-3));
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      const double x = 0.2e-3 * i;
      const double y = 0.2e-3 * j;
      endoscan::stereo::SurfacePoint p;
      p.x = static_cast<float>(x);
      p.y = static_cast<float>(y);
      p.z = static_cast<float>(surface.height(x, y));
      const auto n = surface.normal(x, y);
      p.normal_x = static_cast<float>(n.x());
      p.normal_y = static_cast<float>(n.y());
      p.normal_z = static_cast<float>(n.z());
      cloud.points.push_back(p);
    }
  }
  return cloud;
}

}  // namespace endoscan::test
