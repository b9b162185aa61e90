#pragma once
/// @file macro_texture.hpp
/// Millimetre-scale appearance of the tissue as the stereo laparoscope sees it.

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <random>

namespace endoscan::sim {

/// What the tissue looks like from 50-100 mm. Lengths in metres, colours BGR albedo in [0, 1].
/// Defaults: pink, slightly blotchy tissue with a few branching vessels, many capillaries and
/// scattered fat/petechia specks, over a 48 x 38 mm domain (the default 40 x 30 mm patch plus
/// a margin), baked at 40 um per texel (finer than the camera's ~70 um footprint at 60 mm).
struct MacroTextureConfig {
  std::uint32_t seed = 3;
  double extent_x_m = 0.048;  ///< baked domain, centred on the tissue frame's origin
  double extent_y_m = 0.038;
  double texel_m = 4e-5;
  std::array<double, 3> base_bgr{0.36, 0.39, 0.84};
  double noise_contrast = 0.18;   ///< std of the multi-scale brightness modulation (relative)
  double redness_variation = 0.08;  ///< std of an independent modulation of the red channel
  double finest_noise_m = 1e-4;    ///< smallest noise scale (~1.5 px at 60 mm: stereo texture)
  double coarsest_noise_m = 8e-3;
  int large_vessels = 7;
  double large_vessel_width_m = 4.5e-4;
  int capillaries = 60;
  double capillary_width_m = 1.2e-4;
  std::array<double, 3> vessel_bgr{0.22, 0.16, 0.48};
  double speck_density_per_mm2 = 0.35;
  double speck_diameter_m = 1.6e-4;
  std::array<double, 3> fat_speck_bgr{0.62, 0.82, 0.93};
  std::array<double, 3> dark_speck_bgr{0.18, 0.12, 0.40};
  double gloss_mean = 0.55;       ///< specular weight of the wet surface, patchy around this
  double gloss_variation = 0.35;
  double bump_slope = 0.06;       ///< std of the micro-relief's slope (~3.4 deg): speckled gloss
};

/// Deterministic (one std::mt19937 from the seed), procedurally generated albedo of the
/// tissue over its frame T's (x, y) plane: multi-scale value noise (octaves from
/// coarsest_noise_m down to finest_noise_m), random-walk branching vessels, capillaries and
/// specks, plus a "gloss" map that modulates the wet specular highlights and a micro-relief
/// slope map that breaks them into speckles. The whole domain is
/// baked into texture maps at construction (about 0.2 s for the defaults), so sample() is a
/// bilinear lookup; outside the domain the edge texel repeats. Texture is present everywhere
/// at 1-10 px scales, so stereo matchers (ELAS, SGBM) find support across the whole patch.
class MacroTexture {
 public:
  struct Sample {
    cv::Vec3f bgr;  ///< albedo in [0, 1]
    float gloss = 0.0f;
    cv::Vec2f slope;  ///< micro-relief gradient (dh/dx, dh/dy) along the tissue's x and y
  };

  explicit MacroTexture(const MacroTextureConfig& config = {});

  /// Albedo and gloss at tissue coordinates (x, y) in metres.
  Sample sample(double x_m, double y_m) const;
  /// The baked albedo (CV_32FC3, row index along y_T, column along x_T, texel (0, 0) at
  /// (-extent_x/2, -extent_y/2)) and gloss (CV_32F).
  const cv::Mat& albedo_map() const { return albedo_; }
  const cv::Mat& gloss_map() const { return gloss_; }
  const cv::Mat& slope_map() const { return slope_; }  ///< CV_32FC2
  /// The albedo as an 8-bit BGR image, for snapshots and documentation.
  cv::Mat albedo_bgr8() const;
  const MacroTextureConfig& config() const { return config_; }

 private:
  void make_slopes(cv::Size size, std::mt19937& random);

  MacroTextureConfig config_;
  cv::Mat albedo_;
  cv::Mat gloss_;
  cv::Mat slope_;
};

}  // namespace endoscan::sim
