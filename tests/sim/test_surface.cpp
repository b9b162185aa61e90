// The tissue surface: where it is, how much its normals vary, and that its mesh and its
// analytic shape agree.
#include "endoscan/sim/surface.hpp"
#include "endoscan/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace endoscan::sim {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

Surface default_surface() { return Surface(SurfaceConfig{}, WorldConfig::default_camera_tissue()); }

TEST(Surface, KidneyPatchIs40By30MmAnd50To100MmFromTheCamera) {
  const Surface surface = default_surface();
  const Surface::Mesh mesh = surface.mesh(0.001);
  double nearest_m = 1.0, farthest_m = 0.0;
  for (const Vec3& vertex : mesh.vertices_camera) {
    nearest_m = std::min(nearest_m, vertex.z());
    farthest_m = std::max(farthest_m, vertex.z());
  }
  EXPECT_GE(nearest_m, 0.050);
  EXPECT_LE(farthest_m, 0.100);
  EXPECT_NEAR(mesh.tissue_xy.back().x() - mesh.tissue_xy.front().x(), 0.040, 1e-9);
  EXPECT_NEAR(mesh.tissue_xy.back().y() - mesh.tissue_xy.front().y(), 0.030, 1e-9);
}

TEST(Surface, NormalsVaryByAtLeastThirtyDegreesAcrossThePatch) {
  const Surface surface = default_surface();
  double widest_deg = 0.0;
  const Vec3 centre = surface.normal(0.0, 0.0);
  for (int i = -20; i <= 20; ++i) {
    for (int j = -15; j <= 15; ++j) {
      const double x = 0.001 * i;
      const double y = 0.001 * j;
      const double angle = std::acos(std::clamp(surface.normal(x, y).dot(centre), -1.0, 1.0));
      widest_deg = std::max(widest_deg, angle * kRadToDeg);
    }
  }
  EXPECT_GE(widest_deg, 30.0) << "the issue asks for normals varying by 30 degrees or more";
  EXPECT_LE(widest_deg, 75.0) << "steeper than a kidney phantom";
}

TEST(Surface, CameraRayHitsTheMeshedSurfaceWhereTheHeightFieldSays) {
  const Surface surface = default_surface();
  const auto hit = surface.intersect_camera(Vec3::Zero(), Vec3::UnitZ());
  ASSERT_TRUE(hit.has_value());
  const Vec3 in_tissue = surface.T_camera_tissue().inverse() * *hit;
  EXPECT_NEAR(in_tissue.z(), surface.height(in_tissue.x(), in_tissue.y()), 1e-7);
}

TEST(Surface, FlatPlateForTheGridPhantom) {
  SurfaceConfig config;
  config.flat = true;
  const Surface surface(config, WorldConfig::default_camera_tissue());
  EXPECT_EQ(surface.height(0.01, -0.01), 0.0);
  EXPECT_NEAR(surface.normal(0.005, 0.003).z(), 1.0, 1e-12);
}

}  // namespace
}  // namespace endoscan::sim
