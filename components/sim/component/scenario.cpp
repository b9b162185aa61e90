#include "scenario.hpp"

#include <cmath>

namespace endoscan::sim {
namespace {

constexpr double kMm = 1e-3;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

void declare_tissue(const core::Params& p, WorldConfig* world) {
  const std::string kind = p.declare("tissue.texture", "fibrous",
                                     "Micro texture under the endomicroscope",
                                     {"fibrous", "cellular", "grid"});
  world->micro_texture.kind = texture_kind_from_string(kind);
  world->micro_texture.seed = static_cast<std::uint32_t>(
      p.declare("tissue.seed", 1, "Seed of the tissue's shape and textures", {0.0, 1e9}));
  world->surface.seed = world->micro_texture.seed;
  world->surface.flat = p.declare("tissue.flat", kind == "grid",
                                  "A flat plate (the printed grid phantom) instead of a dome");
  world->surface.size_x = kMm * p.declare("tissue.size_x_mm", 40.0, "Patch width", {5.0, 100.0});
  world->surface.size_y = kMm * p.declare("tissue.size_y_mm", 30.0, "Patch height", {5.0, 100.0});
  world->surface.dome_height =
      kMm * p.declare("tissue.dome_height_mm", 8.0, "Height of the kidney-like dome", {0.0, 20.0});
  world->surface.ripple_amplitude = kMm * p.declare("tissue.ripple_mm", 0.25,
                                                    "Amplitude of the undulations", {0.0, 3.0});
}

void declare_placement(const core::Params& p, WorldConfig* world) {
  const double distance_m = kMm * p.declare("tissue.distance_mm", 75.0,
                                            "Tissue centre to the camera along z", {50.0, 100.0});
  const double tilt_rad = kDeg * p.declare("tissue.tilt_deg", 20.0,
                                           "Tilt of the patch about the camera's x", {-60.0, 60.0});
  world->T_camera_tissue = Pose::Identity();
  world->T_camera_tissue.translation() = Vec3(0.0, 0.0, distance_m);
  world->T_camera_tissue.linear() = (Eigen::AngleAxisd(tilt_rad, Vec3::UnitX()) *
                                     Eigen::AngleAxisd(3.14159265358979323846, Vec3::UnitX()))
                                        .toRotationMatrix();
  const auto rcm_mm = p.declare("psm.rcm_camera_mm", std::vector<double>{20.0, 20.0, 10.0},
                                "Remote centre of motion in the camera frame", {-200.0, 200.0});
  if (rcm_mm.size() != 3) throw core::ParameterError("psm.rcm_camera_mm: needs 3 values");
  const Vec3 rcm = kMm * Vec3(rcm_mm[0], rcm_mm[1], rcm_mm[2]);
  world->T_camera_base = Pose::Identity();
  world->T_camera_base.translation() = rcm;
  world->T_camera_base.linear() =
      rotation_aiming_z(-(Vec3(0.0, 0.0, distance_m) - rcm).normalized());
}

void declare_devices(const core::Params& p, WorldConfig* world) {
  world->stereo_renderer.noise_sigma_grey =
      p.declare("camera.noise_sigma", 2.5, "Laparoscope image noise (grey levels)", {0.0, 20.0});
  world->pcle.fov_um = p.declare("pcle.fov_um", 240.0, "Endomicroscope field of view", {50.0, 1000.0});
  world->pcle.image_rotation_deg = p.declare("pcle.image_rotation_deg", 0.0, "pCLE image roll about z_D (R_D^I), deg", {-180.0, 180.0});
  world->pcle.read_noise_dn = p.declare("pcle.read_noise_dn", 1.5, "Read noise", {0.0, 50.0});
  world->pcle.seed = static_cast<std::uint32_t>(
      p.declare("pcle.seed", 1, "Seed of the endomicroscope's noise", {0.0, 1e9}));
  world->psm.error.seed = static_cast<std::uint32_t>(
      p.declare("psm.error_seed", 1, "Seed of the arm's calibration error draw", {0.0, 1e9}));
  world->tip_beyond_ee_m = kMm * p.declare("psm.tip_beyond_ee_mm", 4.0,
                                           "Probe tip beyond the end effector along z_E", {0.0, 50.0});
  // The adapter's printed face is angled back up the probe so that a laparoscope looking down
  // the instrument sees the dots at 10-40 degrees, not edge-on, over the scan poses.
  world->instrument.marker_tilt_rad = kDeg * p.declare(
      "instrument.marker_tilt_deg", 40.0, "Marker face turned toward the camera about x_M", {-60.0, 60.0});
  world->tracker_noise_m = kMm * p.declare("truth.tracker_noise_mm", 0.1,
                                           "Optical tracker noise", {0.0, 5.0});
  world->marker_file = p.declare("marker_file", std::string(ENDOSCAN_SOURCE_DIR) +
                                 "/config/marker/keydot.yaml", "Marker geometry (dots in mm)");
}

void declare_rates(const core::Params& p, SimRates* rates) {
  rates->camera_hz = p.declare("rates.camera_hz", 25.0, "Laparoscope frame rate", {1.0, 100.0});
  rates->pcle_hz = p.declare("rates.pcle_hz", 80.0, "Endomicroscope frame rate", {1.0, 200.0});
  rates->psm_hz = p.declare("rates.psm_hz", 100.0, "PSM topic rate", {10.0, 1000.0});
  rates->clock_hz = p.declare("rates.clock_hz", 200.0, "/clock rate", {10.0, 2000.0});
  rates->real_time_factor = p.declare("time.real_time_factor", 1.0,
                                      "Simulated seconds per wall second", {0.05, 50.0});
  rates->pcle_port = p.declare("pcle.port", 7100, "Frame server TCP port (0 = any free one)",
                               {0.0, 65535.0});
}

}  // namespace

WorldConfig declare_scenario(const core::Params& params, SimRates* rates) {
  WorldConfig world;
  declare_tissue(params, &world);
  declare_placement(params, &world);
  declare_devices(params, &world);
  declare_rates(params, rates);
  return world;
}

Pose probe_on_surface(const Surface& surface, double x_m, double y_m, double standoff_m) {
  const Pose& T_ct = surface.T_camera_tissue();
  const Vec3 normal_c = T_ct.linear() * surface.normal(x_m, y_m);
  const Vec3 point_c = T_ct * Vec3(x_m, y_m, surface.height(x_m, y_m));
  const Vec3 z_d = -normal_c;
  // The marker's face is on the -y_D side: turn it toward the camera (-z_C).
  Vec3 y_d = Vec3::UnitZ() - Vec3::UnitZ().dot(z_d) * z_d;
  y_d = y_d.norm() > 1e-6 ? y_d.normalized() : Vec3::UnitY();
  Pose pose = Pose::Identity();
  pose.linear().col(0) = y_d.cross(z_d);
  pose.linear().col(1) = y_d;
  pose.linear().col(2) = z_d;
  pose.translation() = point_c - standoff_m * z_d;
  return pose;
}

}  // namespace endoscan::sim
