#pragma once
/// @file micro_texture.hpp
/// Procedural micro texture of the tissue surface as the endomicroscope sees it: a
/// fluorescence pattern over the whole tissue plane, continuous, non-repeating and
/// deterministic for a seed, evaluated in tissue-frame micrometres.

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace endoscan::sim {

enum class TextureKind { fibrous, cellular, grid };

/// "fibrous" / "cellular" / "grid"; throws std::invalid_argument on anything else.
TextureKind texture_kind_from_string(const std::string& name);
std::string to_string(TextureKind kind);

/// Stained lens tissue paper (the paper's phantom): overlapping, gently curved fibres, bright
/// in fluorescence, with fibril striations along them, on a dim stained background.
struct FibrousConfig {
  double cell_um = 150.0;          ///< hashing cell: fibres are spawned per cell of this size
  double fibres_per_cell = 3.0;    ///< mean (Poisson) fibres per cell: ~16 cross a 240 um view
  double length_min_um = 200.0;    ///< fibre length range (lens tissue: hundreds of um)
  double length_max_um = 800.0;
  double width_min_um = 5.0;       ///< fibre width range (5-20 um)
  double width_max_um = 20.0;
  double max_curvature_per_um = 1.0 / 800.0;  ///< bend radius >= 800 um
  double taper_um = 8.0;           ///< fibre ends narrow over this length
  double wave_amplitude_um = 4.0;  ///< fibres meander sideways by up to this much
  double wave_length_min_um = 80.0;   ///< over wavelengths in this range
  double wave_length_max_um = 250.0;
  double fibril_period_um = 2.5;   ///< striation spacing across a fibre
  double fibril_contrast = 0.3;    ///< 0 = smooth fibres
  double background = 0.05;        ///< stain level between fibres
  double gain = 2.0;               ///< brightness scale of one fibre (overlaps saturate)
};

/// Gastric-mucosa-like epithelium: Voronoi cells with dark membranes and bright nuclei,
/// interrupted by round gland pits (dark lumen, bright rim).
struct CellularConfig {
  double cell_um = 16.0;           ///< feature-point grid: cells come out ~10-25 um across
  double jitter = 0.8;             ///< site jitter, fraction of a grid cell (0..0.8: beyond,
                                   ///< the 5x5 block no longer holds the two nearest sites)
  double border_um = 1.5;          ///< membrane width (dark)
  double border_level = 0.08;      ///< membrane brightness
  double cytoplasm_min = 0.30;     ///< per-cell cytoplasm brightness range
  double cytoplasm_max = 0.55;
  double nucleus_radius_min_um = 2.5;
  double nucleus_radius_max_um = 4.0;
  double nucleus_brightness = 0.95;
  double pit_cell_um = 150.0;      ///< one gland pit candidate per cell of this size
  double pit_probability = 0.6;
  double pit_radius_min_um = 12.0; ///< lumen radius range
  double pit_radius_max_um = 28.0;
  double pit_rim_um = 8.0;         ///< bright epithelial rim around a pit
  double pit_level = 0.03;         ///< lumen brightness
};

/// The printed accuracy phantom: dark printed lines on fluorescent paper (the paper itself
/// carries a fibrous texture, seed + 1) and round through-holes (dark) at the centres of the
/// squares. Lines run along x = origin_x_um + k * pitch_um and y = origin_y_um + k * pitch_um;
/// hole (i, j) is centred at origin + ((i + 0.5) pitch, (j + 0.5) pitch).
struct GridConfig {
  double pitch_um = 1000.0;        ///< 1 mm squares
  double line_width_um = 100.0;    ///< 0.1 mm lines
  double hole_diameter_um = 200.0; ///< 0 disables the holes
  double origin_x_um = 0.0;        ///< a line intersection, tissue frame
  double origin_y_um = 0.0;
  double line_level = 0.04;        ///< printed ink brightness
  double hole_level = 0.0;         ///< no tissue in a hole
  double paper_base = 0.4;         ///< paper brightness = base + (1 - base) * fibrous

  /// Centre of hole (i, j) in tissue micrometres (the truth for accuracy evaluation).
  Eigen::Vector2d hole_centre_um(long i, long j) const;
};

struct MicroTextureConfig {
  TextureKind kind = TextureKind::fibrous;
  std::uint32_t seed = 1;          ///< the only source of the pattern's randomness
  double edge_softness_um = 0.5;   ///< smoothing of hard edges (membranes, lines, holes)
  FibrousConfig fibrous;
  CellularConfig cellular;
  GridConfig grid;
};

/// Affine map from frame pixel centres to tissue coordinates: pixel (col, row) lands at
/// origin_um + col * d_col_um + row * d_row_um (tissue x, y in micrometres).
struct PixelToTissue {
  Eigen::Vector2d origin_um = Eigen::Vector2d::Zero();
  Eigen::Vector2d d_col_um = Eigen::Vector2d(1.0, 0.0);
  Eigen::Vector2d d_row_um = Eigen::Vector2d(0.0, 1.0);

  Eigen::Vector2d at(double col, double row) const {
    return origin_um + col * d_col_um + row * d_row_um;
  }
};

/// The micro texture: value(x_um, y_um) in [0, 1] anywhere on the tissue plane. Every feature
/// (fibre, cell, pit, hole) is generated from a counter-based hash of (seed, grid cell), so the
/// pattern is infinite, never tiles, and is the same whichever order it is queried in; there is
/// no global feature list. value() is the reference; render() gives the same numbers (to float
/// rounding) for a whole pixel grid 10-500x faster, gathering the features once per frame and
/// binning them per 8x8-pixel tile.
/// Copies share the (immutable) implementation and are cheap; both calls are thread-safe.
class MicroTexture {
 public:
  /// Throws std::invalid_argument naming the field on a bad configuration.
  explicit MicroTexture(const MicroTextureConfig& config = {});

  double value(double x_um, double y_um) const;
  /// Fills `out` (resized to `size`, CV_32F) with value() at every pixel centre of `map`.
  void render(const PixelToTissue& map, cv::Size size, cv::Mat& out) const;

  const MicroTextureConfig& config() const { return config_; }

  class Field;  // one per kind, in micro_texture.cpp

 private:
  MicroTextureConfig config_;
  std::shared_ptr<const Field> field_;
};

}  // namespace endoscan::sim
