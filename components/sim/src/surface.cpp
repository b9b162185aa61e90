#include "endoscan/sim/surface.hpp"

#include <cmath>
#include <random>

namespace endoscan::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kGradientStep = 1e-6;  // metres: well below any feature of the shape
constexpr double kMarchStep = 2e-4;     // metres along a ray before bisection
constexpr int kBisections = 40;
}  // namespace

Surface::Surface(const SurfaceConfig& config, const Pose& T_camera_tissue)
    : config_(config), T_camera_tissue_(T_camera_tissue) {
  std::mt19937 random(config.seed);
  std::uniform_real_distribution<double> phase(0.0, kTwoPi);
  ripple_phase_x_ = phase(random);
  ripple_phase_y_ = phase(random);
}

double Surface::height(double x, double y) const {
  if (config_.flat) return 0.0;
  // The crest bends along a parabola: a bean, not an egg.
  const double bent_y = y - config_.bean_curvature * x * x / config_.size_x;
  const double dome = config_.dome_height *
                      std::exp(-0.5 * (x * x / (config_.dome_sigma_x * config_.dome_sigma_x) +
                                       bent_y * bent_y /
                                           (config_.dome_sigma_y * config_.dome_sigma_y)));
  const double k = kTwoPi / config_.ripple_wavelength;
  const double ripple = config_.ripple_amplitude *
                        (std::sin(k * x + ripple_phase_x_) * std::cos(0.7 * k * y + ripple_phase_y_));
  return dome + ripple;
}

Vec3 Surface::normal(double x, double y) const {
  const double dhdx = (height(x + kGradientStep, y) - height(x - kGradientStep, y)) /
                      (2.0 * kGradientStep);
  const double dhdy = (height(x, y + kGradientStep) - height(x, y - kGradientStep)) /
                      (2.0 * kGradientStep);
  return Vec3(-dhdx, -dhdy, 1.0).normalized();
}

bool Surface::contains(double x, double y) const {
  return std::abs(x) <= 0.5 * config_.size_x && std::abs(y) <= 0.5 * config_.size_y;
}

std::optional<double> Surface::intersect(const Vec3& origin, const Vec3& direction,
                                         double max_distance) const {
  auto above = [&](double t) {
    const Vec3 p = origin + t * direction;
    return p.z() - height(p.x(), p.y());
  };
  double previous_t = 0.0;
  if (above(0.0) <= 0.0) return std::nullopt;  // starts inside the tissue
  const auto steps = static_cast<int>(max_distance / kMarchStep);
  for (int step = 1; step <= steps; ++step) {
    const double t = step * kMarchStep;
    const double gap = above(t);
    if (gap > 0.0) {
      previous_t = t;
      continue;
    }
    double low = previous_t;
    double high = t;
    for (int i = 0; i < kBisections; ++i) {
      const double mid = 0.5 * (low + high);
      (above(mid) > 0.0 ? low : high) = mid;
    }
    const Vec3 hit = origin + high * direction;
    if (!contains(hit.x(), hit.y())) return std::nullopt;
    return high;
  }
  return std::nullopt;
}

std::optional<Vec3> Surface::intersect_camera(const Vec3& origin_c,
                                              const Vec3& direction_c) const {
  const Pose T_tissue_camera = T_camera_tissue_.inverse();
  const Vec3 origin = T_tissue_camera * origin_c;
  const Vec3 direction = T_tissue_camera.linear() * direction_c;
  const auto t = intersect(origin, direction);
  if (!t) return std::nullopt;
  return origin_c + *t * direction_c;
}

Surface::Mesh Surface::mesh(double spacing) const {
  Mesh mesh;
  mesh.nx = static_cast<int>(std::ceil(config_.size_x / spacing)) + 1;
  mesh.ny = static_cast<int>(std::ceil(config_.size_y / spacing)) + 1;
  for (int j = 0; j < mesh.ny; ++j) {
    for (int i = 0; i < mesh.nx; ++i) {
      const double x = -0.5 * config_.size_x + config_.size_x * i / (mesh.nx - 1);
      const double y = -0.5 * config_.size_y + config_.size_y * j / (mesh.ny - 1);
      mesh.tissue_xy.emplace_back(x, y);
      mesh.vertices_camera.push_back(T_camera_tissue_ * Vec3(x, y, height(x, y)));
    }
  }
  return mesh;
}

}  // namespace endoscan::sim
