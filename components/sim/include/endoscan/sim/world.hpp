#pragma once
/// @file world.hpp
/// The one simulated world: tissue, arm, instrument, laparoscope and endomicroscope.

#include "endoscan/sim/camera_model.hpp"
#include "endoscan/sim/geometry.hpp"
#include "endoscan/sim/instrument.hpp"
#include "endoscan/sim/macro_texture.hpp"
#include "endoscan/sim/marker.hpp"
#include "endoscan/sim/micro_texture.hpp"
#include "endoscan/sim/pcle_renderer.hpp"
#include "endoscan/sim/psm_sim.hpp"
#include "endoscan/sim/stereo_renderer.hpp"
#include "endoscan/sim/surface.hpp"

#include <memory>
#include <random>
#include <string>

namespace endoscan::sim {

/// Where things are and what they are made of. The poses are the truth that perception and
/// calibration must recover; only the simulator knows them.
struct WorldConfig {
  SurfaceConfig surface;
  /// The tissue patch 75 mm in front of the camera, tilted 20 degrees about x_C.
  Pose T_camera_tissue = default_camera_tissue();
  /// The PSM's remote centre of motion beside and above the camera's view, its -z_B (the shaft
  /// at q = 0) aimed at the tissue centre.
  Pose T_camera_base = default_camera_base();
  /// The probe tip beyond the end effector along z_E (held in the jaws).
  double tip_beyond_ee_m = 0.004;
  MacroTextureConfig macro_texture;
  MicroTextureConfig micro_texture;
  StereoCameraConfig stereo_camera;
  StereoRendererConfig stereo_renderer;
  InstrumentConfig instrument;
  std::string marker_file;  ///< config/marker/keydot.yaml
  PcleRendererConfig pcle;
  PsmSimConfig psm;
  double tracker_noise_m = 1e-4;  ///< the optical tracker's (Optotrak's) position noise
  std::uint32_t seed = 1;         ///< tracker noise

  static Pose default_camera_tissue();
  static Pose default_camera_base();
};

/// Owns every simulated thing and answers every question about them: the arm's state (its
/// CRTK interface), the true poses of end effector, marker and tip in the camera frame, and
/// the images the laparoscope and the endomicroscope see. Deterministic for a config. Not
/// thread-safe: the simulator calls it from its world thread only.
class World {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  explicit World(const WorldConfig& config);

  void step(double dt_s);
  PsmSim& psm() { return psm_; }
  const PsmSim& psm() const { return psm_; }

  Pose T_camera_ee() const { return config_.T_camera_base * psm_.true_cp(); }
  Pose T_camera_tip() const { return T_camera_ee() * T_ee_tip_; }
  Pose T_camera_marker() const { return T_camera_tip() * instrument_.T_M_D().inverse(); }
  Pose T_tissue_tip() const { return config_.T_camera_tissue.inverse() * T_camera_tip(); }
  /// The true tip position seen by a noisy optical tracker (camera frame).
  Pose tracked_tip(std::mt19937& random) const;
  const Pose& T_ee_tip() const { return T_ee_tip_; }

  StereoFrame render_stereo(const Pose& T_camera_tip_shutter_open);
  /// The left camera's depth of the tissue alone (CV_32F metres, 0 where none): ground truth.
  cv::Mat render_tissue_depth() { return stereo_renderer_->render_tissue_only().left_depth_m; }
  /// The stereo pair with no instrument in view, and its left depth (what a surface
  /// reconstruction is measured against).
  StereoFrame render_tissue_stereo() { return stereo_renderer_->render_tissue_only(); }
  /// One endomicroscope frame at the current tip pose, moving at `tip_velocity_camera_mps`.
  cv::Mat render_pcle(const Vec3& tip_velocity_camera_mps, std::uint64_t frame_index);
  ProbeContact contact() const { return pcle_renderer_->contact(T_tissue_tip()); }

  const StereoCamera& camera() const { return camera_; }
  const Surface& surface() const { return surface_; }
  const Instrument& instrument() const { return instrument_; }
  const WorldConfig& config() const { return config_; }

 private:
  WorldConfig config_;
  Surface surface_;
  Marker marker_;
  Instrument instrument_;
  StereoCamera camera_;
  MacroTexture macro_texture_;
  MicroTexture micro_texture_;
  std::unique_ptr<StereoRenderer> stereo_renderer_;
  std::unique_ptr<PcleRenderer> pcle_renderer_;
  PsmSim psm_;
  Pose T_ee_tip_ = Pose::Identity();
};

}  // namespace endoscan::sim
