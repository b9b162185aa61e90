#include "endoscan/sim/instrument.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace endoscan::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kMaxTilt_rad = 1.0471975511965976;  // pi/3: beyond, the plate hits the probe
constexpr double kMaxLength_m = 1.0;

void require_length(double value, const std::string& field) {
  if (!std::isfinite(value) || value <= 0.0 || value > kMaxLength_m) {
    throw std::invalid_argument("instrument: " + field + ": must be in (0, 1] m");
  }
}

void validate(const InstrumentConfig& c) {
  require_length(c.probe_diameter_m, "probe_diameter_m");
  require_length(c.probe_length_m, "probe_length_m");
  require_length(c.shaft_diameter_m, "shaft_diameter_m");
  require_length(c.shaft_start_m, "shaft_start_m");
  require_length(c.shaft_length_m, "shaft_length_m");
  require_length(c.marker_back_m, "marker_back_m");
  require_length(c.marker_standoff_m, "marker_standoff_m");
  require_length(c.plate_thickness_m, "plate_thickness_m");
  if (!std::isfinite(c.marker_tilt_rad) || std::abs(c.marker_tilt_rad) > kMaxTilt_rad) {
    throw std::invalid_argument("instrument: marker_tilt_rad: must be in [-pi/3, pi/3]");
  }
  if (!std::isfinite(c.shaft_pitch_rad) || std::abs(c.shaft_pitch_rad) > kMaxTilt_rad) {
    throw std::invalid_argument("instrument: shaft_pitch_rad: must be in [-pi/3, pi/3]");
  }
  if (c.cylinder_segments < 8 || c.cylinder_segments > 256) {
    throw std::invalid_argument("instrument: cylinder_segments: must be in 8..256");
  }
}

Pose marker_in_tip_frame(const InstrumentConfig& c) {
  Eigen::Matrix3d base;  // columns x_M, y_M, z_M in D (see the header)
  base.col(0) = -Vec3::UnitX();
  base.col(1) = -Vec3::UnitZ();
  base.col(2) = -Vec3::UnitY();
  Pose T_D_M = Pose::Identity();
  // Rotating about x_M by -tilt swings z_M from -y_D toward -z_D.
  T_D_M.linear() = base * Eigen::AngleAxisd(-c.marker_tilt_rad, Vec3::UnitX()).toRotationMatrix();
  T_D_M.translation() = Vec3(0.0, -c.marker_standoff_m, -c.marker_back_m);
  return T_D_M;
}
}  // namespace

Instrument::Instrument(const InstrumentConfig& config, const Marker& marker)
    : config_(config), marker_(marker) {
  validate(config_);
  T_M_D_ = marker_in_tip_frame(config_).inverse();
  // Pitching about x_D by -pitch swings -z_W (the shaft's far end) toward -y_D.
  T_D_W_.linear() = Eigen::AngleAxisd(-config_.shaft_pitch_rad, Vec3::UnitX()).toRotationMatrix();
  T_D_W_.translation() = Vec3(0.0, 0.0, -config_.shaft_start_m);
  add_cylinder(Pose::Identity(), 0.5 * config_.probe_diameter_m, -config_.probe_length_m, 0.0,
               InstrumentMaterial::kProbe);
  add_cylinder(T_D_W_, 0.5 * config_.shaft_diameter_m, -config_.shaft_length_m, 0.0,
               InstrumentMaterial::kShaft);
  add_box_in_marker_frame();
}

void Instrument::add_cylinder(const Pose& frame, double radius, double z_from, double z_to,
                              InstrumentMaterial material) {
  const int n = config_.cylinder_segments;
  auto ring = [&](int i, double z) {
    const double a = kTwoPi * i / n;
    return Vec3(radius * std::cos(a), radius * std::sin(a), z);
  };
  for (int i = 0; i < n; ++i) {
    const Vec3 a0 = ring(i, z_from), a1 = ring(i + 1, z_from);
    const Vec3 b0 = ring(i, z_to), b1 = ring(i + 1, z_to);
    const int base = static_cast<int>(mesh_.vertices.size());
    for (const Vec3& p : {a0, a1, b1, b0}) {
      mesh_.vertices.push_back(frame * p);
      // Smooth shading: radial normals.
      mesh_.normals.emplace_back(frame.linear() * Vec3(p.x(), p.y(), 0.0).normalized());
    }
    mesh_.triangles.push_back({{base, base + 1, base + 2}, material});
    mesh_.triangles.push_back({{base, base + 2, base + 3}, material});
    // End caps fanned from the axis, flat normals along the axis.
    const Vec3 c_to(0.0, 0.0, z_to), c_from(0.0, 0.0, z_from);
    add_quad({frame * c_to, frame * b0, frame * b1, frame * c_to}, frame.linear() * Vec3::UnitZ(),
             material);
    add_quad({frame * c_from, frame * a1, frame * a0, frame * c_from},
             -(frame.linear() * Vec3::UnitZ()), material);
  }
}

void Instrument::add_quad(const std::array<Vec3, 4>& corners, const Vec3& normal,
                          InstrumentMaterial material) {
  const int base = static_cast<int>(mesh_.vertices.size());
  for (const Vec3& p : corners) {
    mesh_.vertices.push_back(p);
    mesh_.normals.push_back(normal);
  }
  mesh_.triangles.push_back({{base, base + 1, base + 2}, material});
  // A quad whose last corner repeats its first is a triangle (cylinder caps).
  if (!corners[3].isApprox(corners[0])) {
    mesh_.triangles.push_back({{base, base + 2, base + 3}, material});
  }
}

void Instrument::add_box_in_marker_frame() {
  const Pose T_D_M = T_M_D_.inverse();
  const double hx = 0.5 * marker_.plate_width_m();
  const double hy = 0.5 * marker_.plate_height_m();
  const double hz = 0.5 * config_.plate_thickness_m;
  const Vec3 centre(0.0, 0.0, -hz);
  // (normal, u, v) with u x v = normal: corners c -u -v, c +u -v, c +u +v, c -u +v are CCW.
  const std::array<std::array<Vec3, 3>, 6> faces{{
      {Vec3::UnitZ(), Vec3(hx, 0, 0), Vec3(0, hy, 0)},
      {-Vec3::UnitZ(), Vec3(0, hy, 0), Vec3(hx, 0, 0)},
      {Vec3::UnitX(), Vec3(0, hy, 0), Vec3(0, 0, hz)},
      {-Vec3::UnitX(), Vec3(0, 0, hz), Vec3(0, hy, 0)},
      {Vec3::UnitY(), Vec3(0, 0, hz), Vec3(hx, 0, 0)},
      {-Vec3::UnitY(), Vec3(hx, 0, 0), Vec3(0, 0, hz)},
  }};
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const auto& [n, u, v] = faces[f];
    const Vec3 c = centre + n.cwiseProduct(Vec3(hx, hy, hz));
    const std::array<Vec3, 4> corners{T_D_M * (c - u - v), T_D_M * (c + u - v),
                                      T_D_M * (c + u + v), T_D_M * (c - u + v)};
    add_quad(corners, T_D_M.linear() * n,
             f == 0 ? InstrumentMaterial::kMarkerFace : InstrumentMaterial::kAdapter);
  }
}

}  // namespace endoscan::sim
