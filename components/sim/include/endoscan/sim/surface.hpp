#pragma once
/// @file surface.hpp
/// The tissue surface: a smooth height field shaped like a kidney phantom.

#include "endoscan/sim/geometry.hpp"

#include <cstdint>
#include <optional>
#include <vector>

namespace endoscan::sim {

/// Shape of the tissue patch, in its own frame T (lengths in metres).
struct SurfaceConfig {
  double size_x = 0.040;        ///< patch extent along x_T (40 mm)
  double size_y = 0.030;        ///< patch extent along y_T (30 mm)
  double dome_height = 0.008;   ///< height of the kidney-like dome at its crest
  double dome_sigma_x = 0.012;  ///< Gaussian widths of the dome
  double dome_sigma_y = 0.010;
  double bean_curvature = 0.15; ///< bends the dome's crest like a kidney (1/m scale, 0 = straight)
  double ripple_amplitude = 0.00025;  ///< small undulations on top (0.25 mm)
  double ripple_wavelength = 0.008;
  std::uint32_t seed = 1;       ///< phases of the undulations
  bool flat = false;            ///< a flat plate (the printed grid phantom)
};

/// The tissue surface z = h(x, y) in frame T over the patch |x| <= size_x/2, |y| <= size_y/2,
/// placed in the camera frame by `T_camera_tissue`. The shape is analytic, so height and
/// normal are exact at any resolution (the endomicroscope looks at micrometres), and
/// deterministic for a seed. Outside the patch the height continues smoothly but
/// `contains()` is false.
class Surface {
 public:
  Surface(const SurfaceConfig& config, const Pose& T_camera_tissue);

  double height(double x, double y) const;
  /// Unit normal at (x, y, h(x, y)) in frame T, pointing out of the tissue (+z side).
  Vec3 normal(double x, double y) const;
  bool contains(double x, double y) const;
  /// First intersection of a ray (origin, unit direction in frame T) with the surface, as
  /// the distance along the ray; nullopt if it misses the patch within `max_distance`.
  std::optional<double> intersect(const Vec3& origin, const Vec3& direction,
                                  double max_distance = 1.0) const;
  /// Same in the camera frame: returns the hit point in the camera frame.
  std::optional<Vec3> intersect_camera(const Vec3& origin_c, const Vec3& direction_c) const;

  /// A regular grid of vertices (row-major, nx by ny) over the patch in the camera frame, for
  /// rasterising; `spacing` in metres.
  struct Mesh {
    int nx = 0;
    int ny = 0;
    std::vector<Vec3> vertices_camera;
    std::vector<Eigen::Vector2d> tissue_xy;  ///< (x, y) in frame T of each vertex
  };
  Mesh mesh(double spacing) const;

  const Pose& T_camera_tissue() const { return T_camera_tissue_; }
  const SurfaceConfig& config() const { return config_; }

 private:
  SurfaceConfig config_;
  Pose T_camera_tissue_;
  double ripple_phase_x_ = 0.0;
  double ripple_phase_y_ = 0.0;
};

}  // namespace endoscan::sim
