#pragma once
/// @file pcle_renderer.hpp
/// The simulated fibre-bundle line-scanning confocal endomicroscope (pCLE): a 300x300 mono8
/// frame of the micro texture under the probe tip, as the real frame server would send it.

#include "endoscan/sim/fibre_bundle.hpp"
#include "endoscan/sim/geometry.hpp"
#include "endoscan/sim/micro_texture.hpp"
#include "endoscan/sim/surface.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <optional>

namespace endoscan::sim {

/// Optics, motion and detector of the probe. Defaults: the paper's system (240 um field of
/// view, 300x300 at 80 Hz, ~20 um optical sectioning) and the real bundle's black level.
struct PcleRendererConfig {
  double fov_um = 240.0;               ///< bundle disc diameter on the tissue = field of view
  int width_px = 300;                  ///< frame size; the pixel pitch is fov_um / width_px
  int height_px = 300;
  double frame_rate_hz = 80.0;         ///< one frame per period; lines scanned across it
  double optical_resolution_um = 2.5;  ///< lateral PSF FWHM (~2 core spacings): the low-pass
  double depth_of_field_um = 20.0;     ///< FWHM of the (Lorentzian) axial response
  double focus_offset_um = 0.0;        ///< focal plane beyond the tip face (0: contact probe)
  double defocus_blur_per_um = 0.5;    ///< blur FWHM gained per um of defocus (NA ~0.25)
  double contact_tolerance_um = 5.0;   ///< in contact when the surface is at most this far
  double pressure_threshold_um = 50.0; ///< indentation (tip past the surface) tolerated
  double pressure_scale_um = 100.0;    ///< beyond it, contrast falls as exp(-excess / scale)
  double pressure_blur_per_um = 0.05;  ///< and blur FWHM grows by this per um of excess
  bool line_scan_skew = true;          ///< rows are acquired in sequence over the period
  double line_exposure_s = 0.002;      ///< per-line integration: motion smears over it
  double gain_dn = 200.0;              ///< DN for texture 1 at unit bundle response, in focus
  double photons_per_dn = 4.0;         ///< shot noise: variance (DN^2) = signal (DN) / this
  double read_noise_dn = 1.5;          ///< Gaussian read noise sd
  double dark_offset_dn = 6.0;         ///< black level (real bundle images: 5.6-8 DN)
  int supersample = 1;                 ///< texture samples per pixel and axis (1-4)
  double max_range_mm = 30.0;          ///< contact() looks this far along +-z_D
  /// R_D^I, in [-180, 180]: the frame is turned by this about z_D relative to the tip frame, as
  /// a probe clamped in the adapter at an unknown roll. Positive turns the frame's column axis
  /// from x_D toward y_D, so the mosaicker's image_rotation_deg (T_D^I = Rz) of the same value
  /// undoes it. The honeycomb stays fixed in the image (it is the bundle, not the tissue).
  double image_rotation_deg = 0.0;
  std::uint32_t seed = 1;              ///< noise; a frame is a function of (seed, frame_index)
  FibreBundleConfig bundle;            ///< the honeycomb; its size fields follow this config
};

/// Where the probe axis meets the surface.
struct ProbeContact {
  bool surface_found = false;  ///< the axis line meets the tissue patch within max_range_mm
  bool in_contact = false;     ///< distance_um <= contact_tolerance_um
  /// From the tip along +z_D to the surface; negative when the tip is pushed into the tissue.
  double distance_um = 0.0;
  Vec3 point_tissue = Vec3::Zero();     ///< axis hit point, frame T (metres)
  Vec3 normal_tissue = Vec3::UnitZ();   ///< surface normal there, frame T
  double incidence_rad = 0.0;           ///< angle between -z_D and the normal
};

/// Where each frame pixel looks: tissue (x, y) in um (PixelToTissue) and the distance from
/// the image plane to the surface along z_D, affine over the frame (tangent plane at the axis
/// hit, see render()).
struct PcleFrameGeometry {
  ProbeContact contact;
  PixelToTissue map;
  double distance_origin_um = 0.0;  ///< distance at pixel (0, 0)
  double distance_d_col_um = 0.0;   ///< change per column
  double distance_d_row_um = 0.0;   ///< change per row
};

/// Renders endomicroscope frames from the tip pose in the tissue frame. Pixel (col, row) sits
/// at Rz(image_rotation_deg) ((col - (W-1)/2) p, (row - (H-1)/2) p) on the tip's image plane
/// (at rotation 0: x along x_D, y along y_D; p = fov_um / W) and is projected along z_D onto
/// the surface. The 240 um field is a plane to the surface (sag ~3 um at the disc edge on a
/// 2.3 mm bend radius), so the projection uses the tangent plane at the axis hit: the map is
/// affine, the texture is sampled once per pixel and the frame costs ~2 ms. Then: lateral
/// low-pass (optics), defocus and pressure blur, the Lorentzian axial response per pixel (out
/// of contact = dark), pressure contrast loss, line-scan skew and smear along the motion, the
/// bundle honeycomb, shot and read noise, mono8. Not thread-safe (scratch buffers); use one renderer per thread.
class PcleRenderer {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  PcleRenderer(const PcleRendererConfig& config, const Surface& surface, const MicroTexture& texture);

  /// Throws std::invalid_argument on a non-finite pose or a non-orthonormal rotation.
  ProbeContact contact(const Pose& T_tissue_tip) const;
  /// nullopt when the axis misses the tissue or meets it within ~6 degrees of grazing.
  std::optional<PcleFrameGeometry> geometry(const Pose& T_tissue_tip,
                                            const Vec3& velocity_tissue_mps = Vec3::Zero()) const;

  /// The frame (CV_8UC1) at the exposure midpoint pose, moving at `velocity_tissue_mps` (tip
  /// linear velocity in frame T; rotation during the exposure is ignored).
  void render(const Pose& T_tissue_tip, const Vec3& velocity_tissue_mps, std::uint64_t frame_index,
              cv::Mat& frame);
  cv::Mat render(const Pose& T_tissue_tip, const Vec3& velocity_tissue_mps = Vec3::Zero(),
                 std::uint64_t frame_index = 0);
  /// Expected signal (CV_32F, DN above the dark offset) before the honeycomb and noise: the
  /// truth a core-removal or mosaicking test compares against.
  void render_signal(const Pose& T_tissue_tip, const Vec3& velocity_tissue_mps, cv::Mat& signal);

  double pixel_um() const { return pixel_um_; }
  const FibreBundle& bundle() const { return bundle_; }
  const PcleRendererConfig& config() const { return config_; }

 private:
  std::optional<double> axis_hit_m(const Vec3& origin, const Vec3& axis) const;
  void apply_line_scan(const Vec3& v_um, const Vec3& axis, PcleFrameGeometry& g) const;
  void sample_texture(const PcleFrameGeometry& g, const cv::Vec2d& smear_px, cv::Mat& out);
  void apply_optics(const PcleFrameGeometry& g, cv::Mat& signal) const;
  void add_noise(const cv::Mat& signal, std::uint64_t frame_index, cv::Mat& frame) const;
  cv::Vec2d smear_px(const PcleFrameGeometry& g, const Vec3& velocity_tissue_mps,
                     const Pose& T_tissue_tip) const;

  PcleRendererConfig config_;
  Surface surface_;
  MicroTexture texture_;
  FibreBundle bundle_;
  double pixel_um_;
  Eigen::Matrix3d R_tip_image_;  ///< R_D^I = Rz(image_rotation_deg): frame axes in the tip frame
  std::array<float, 4096> normal_quantiles_{};
  cv::Mat texture_buffer_, fine_buffer_, signal_buffer_;
};

}  // namespace endoscan::sim
