#pragma once
/// @file fibre_bundle.hpp
/// The imaging fibre bundle's fixed honeycomb: which fraction of the signal each frame pixel
/// receives through the cores, precomputed once.

#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <vector>

namespace endoscan::sim {
namespace detail {
struct Domain;
class DomainGrid;
}  // namespace detail

/// Geometry and look of the bundle. Defaults follow the real bundle images in
/// shared/data/fibre-bundle (measured in components/sim/FRAME_SERVER.md, "Fibre bundle"):
/// ~27,500 cores visible in those images, spacing 0.00573 of the disc diameter, core peak
/// variation 8-11 %, ~15 % vignetting to the rim; 30,000 cores is the bundle's nominal count.
struct FibreBundleConfig {
  int width_px = 300;               ///< frame size
  int height_px = 300;
  double disc_diameter_px = 300.0;  ///< the bundle's image circle, centred in the frame
  int core_count = 30000;           ///< cores inside the disc; sets the lattice spacing
  double position_jitter = 0.04;    ///< per-core position noise, sd as a fraction of spacing
  double domain_size_spacings = 20.0;  ///< lattice domains (drawn multi-fibres), in spacings
  double domain_spacing_cv = 0.03;  ///< relative sd of the spacing between domains (real: ~4 %)
  int relax_iterations = 10;        ///< spring relaxation steps that heal the seams between domains
  double core_diameter_fraction = 0.8;   ///< core spot FWHM / spacing (core + relay optics blur)
  double core_size_cv = 0.08;       ///< relative sd of core diameters
  double transmission_cv = 0.10;    ///< relative sd of core transmissions (real: 0.08-0.11)
  double cladding_level = 0.1;      ///< light leaking through the cladding, relative to a core
  double vignetting = 0.15;         ///< response falls by this fraction from centre to rim
  double edge_rolloff_px = 10.0;    ///< extra fall-off to half over this band at the rim
  int supersample = 4;              ///< the map is drawn at this many sub-pixels per pixel
  std::uint32_t seed = 7;
};

/// One fibre core, in frame pixel coordinates (pixel centres at integers).
struct FibreCore {
  float x_px, y_px;
  float diameter_px;
  float transmission;
};

/// Hexagonal lattices of cores over the bundle disc, in domains of random orientation (the
/// drawn multi-fibres: real bundles show ~15-core domains with unrelated orientations and
/// spacings varying by a few per cent), with per-core position jitter, size and transmission variation,
/// dark cladding, vignetting and a dark outside. response() is the per-pixel fraction of
/// the object's signal that reaches the detector, area-integrated over each pixel from a
/// supersampled drawing; it is 1 on average in the central half of the disc and 0 outside.
/// At the default 300 px disc the spacing is ~1.65 px, finer than the pixel grid can resolve,
/// so the honeycomb shows as a fixed moire-like pattern exactly as the real bundle images do
/// when scaled to a 300 px disc. Built once (~140 ms), immutable after.
class FibreBundle {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  explicit FibreBundle(const FibreBundleConfig& config = {});

  const cv::Mat& response() const { return response_; }    ///< CV_32F, width x height
  const cv::Mat& disc_mask() const { return disc_mask_; }  ///< CV_8U, 255 inside the disc
  const std::vector<FibreCore>& cores() const { return cores_; }
  std::size_t core_count() const { return cores_.size(); }
  /// Nominal nearest-neighbour spacing of the lattice, from core_count and the disc.
  double core_spacing_px() const { return spacing_px_; }
  const FibreBundleConfig& config() const { return config_; }

  /// signal (CV_32F, same size) *= response().
  void apply(cv::Mat& signal) const;

 private:
  void place_cores();
  void add_domain_cores(const detail::Domain& domain, int index, const detail::DomainGrid& grid,
                        std::mt19937& rng);
  void relax();
  static cv::Point2f spring(const FibreCore& core, const FibreCore& other, double spacing);
  void move_inside_disc(const std::vector<cv::Point2f>& step);
  void draw_response();
  void draw_cladding(cv::Mat& canvas) const;
  void apply_falloff();

  FibreBundleConfig config_;
  double spacing_px_ = 0.0;
  std::vector<FibreCore> cores_;
  cv::Mat response_;
  cv::Mat disc_mask_;
};

}  // namespace endoscan::sim
