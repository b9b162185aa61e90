#include "endoscan/sim/world.hpp"

#include <cmath>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTissueDistanceM = 0.075;
constexpr double kTissueTiltRad = 20.0 * kPi / 180.0;

Pose translation(const Vec3& t) {
  Pose pose = Pose::Identity();
  pose.translation() = t;
  return pose;
}

}  // namespace

Pose WorldConfig::default_camera_tissue() {
  // +z_T faces the camera (-z_C), tilted about x so normals vary across the view.
  Pose pose = translation(Vec3(0.0, 0.0, kTissueDistanceM));
  pose.linear() = (Eigen::AngleAxisd(kTissueTiltRad, Vec3::UnitX()) *
                   Eigen::AngleAxisd(kPi, Vec3::UnitX()))
                      .toRotationMatrix();
  return pose;
}

Pose WorldConfig::default_camera_base() {
  // RCM 20 mm right of and below the optical axis, 10 mm in front of the lens: an instrument
  // port beside the laparoscope's, close enough to the tissue normal that the wrist can hold
  // the probe perpendicular to the surface anywhere on the patch.
  const Vec3 rcm(0.020, 0.020, 0.010);
  const Vec3 shaft_direction = (Vec3(0.0, 0.0, kTissueDistanceM) - rcm).normalized();
  Pose pose = translation(rcm);
  pose.linear() = rotation_aiming_z(-shaft_direction);
  return pose;
}

World::World(const WorldConfig& config)
    : config_(config),
      surface_(config.surface, config.T_camera_tissue),
      marker_(Marker::load(config.marker_file)),
      instrument_(config.instrument, marker_),
      camera_(make_stereo_camera(config.stereo_camera)),
      macro_texture_(config.macro_texture),
      micro_texture_(config.micro_texture),
      psm_(config.psm) {
  T_ee_tip_.translation() = Vec3(0.0, 0.0, config.tip_beyond_ee_m);
  stereo_renderer_ = std::make_unique<StereoRenderer>(config.stereo_renderer, camera_, surface_,
                                                      macro_texture_, instrument_);
  pcle_renderer_ = std::make_unique<PcleRenderer>(config.pcle, surface_, micro_texture_);
}

void World::step(double dt_s) { psm_.step(dt_s); }

Pose World::tracked_tip(std::mt19937& random) const {
  std::normal_distribution<double> noise(0.0, config_.tracker_noise_m);
  Pose pose = T_camera_tip();
  pose.translation() += Vec3(noise(random), noise(random), noise(random));
  return pose;
}

StereoFrame World::render_stereo(const Pose& T_camera_tip_shutter_open) {
  return stereo_renderer_->render(T_camera_tip(), T_camera_tip_shutter_open);
}

cv::Mat World::render_pcle(const Vec3& tip_velocity_camera_mps, std::uint64_t frame_index) {
  const Vec3 velocity_tissue = config_.T_camera_tissue.linear().transpose() *
                               tip_velocity_camera_mps;
  return pcle_renderer_->render(T_tissue_tip(), velocity_tissue, frame_index);
}

}  // namespace endoscan::sim
