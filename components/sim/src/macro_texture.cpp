#include "endoscan/sim/macro_texture.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace endoscan::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kMaxTexels = 4.0e7;     // ~480 MB of float BGR: a typo, not a texture
constexpr double kOctaveExponent = 0.25;  // amplitude ~ scale^0.25: coarse blotches dominate,
                                          // fine grain still gives matchers texture
constexpr int kLineShift = 4;             // cv::line sub-texel precision (1/16 texel)
constexpr double kVesselStep_m = 2.5e-4;
constexpr double kLargeVesselOpacity = 0.8;
constexpr double kCapillaryOpacity = 0.45;
constexpr double kSpeckOpacity = 0.7;

void require(bool ok, const std::string& field, const std::string& reason) {
  if (!ok) throw std::invalid_argument("macro texture: " + field + ": " + reason);
}

void require_positive(double value, const std::string& field) {
  require(std::isfinite(value) && value > 0.0, field, "must be finite and > 0");
}

void validate(const MacroTextureConfig& c) {
  require_positive(c.extent_x_m, "extent_x_m");
  require_positive(c.extent_y_m, "extent_y_m");
  require_positive(c.texel_m, "texel_m");
  require(c.extent_x_m * c.extent_y_m / (c.texel_m * c.texel_m) < kMaxTexels, "texel_m",
          "too fine for the extent (over 4e7 texels)");
  require_positive(c.finest_noise_m, "finest_noise_m");
  require(std::isfinite(c.coarsest_noise_m) && c.coarsest_noise_m >= c.finest_noise_m,
          "coarsest_noise_m", "must be >= finest_noise_m");
  require(c.large_vessels >= 0 && c.large_vessels < 1000, "large_vessels", "must be 0..999");
  require(c.capillaries >= 0 && c.capillaries < 10000, "capillaries", "must be 0..9999");
  require_positive(c.large_vessel_width_m, "large_vessel_width_m");
  require_positive(c.capillary_width_m, "capillary_width_m");
  require_positive(c.speck_diameter_m, "speck_diameter_m");
  require(std::isfinite(c.speck_density_per_mm2) && c.speck_density_per_mm2 >= 0.0 &&
              c.speck_density_per_mm2 < 100.0,
          "speck_density_per_mm2", "must be in [0, 100)");
  const std::array<std::pair<double, const char*>, 5> fractions{
      {{c.noise_contrast, "noise_contrast"}, {c.redness_variation, "redness_variation"},
       {c.gloss_mean, "gloss_mean"}, {c.gloss_variation, "gloss_variation"},
       {c.bump_slope, "bump_slope"}}};
  for (const auto& [value, name] : fractions) {
    require(std::isfinite(value) && value >= 0.0 && value <= 1.0, name, "must be in [0, 1]");
  }
}

/// One octave of value noise: a coarse grid of N(0, 1) values, upsampled bicubically.
cv::Mat noise_octave(cv::Size size, double cells_x, double cells_y, std::mt19937& random) {
  const int gw = std::max(2, static_cast<int>(std::ceil(cells_x)) + 2);
  const int gh = std::max(2, static_cast<int>(std::ceil(cells_y)) + 2);
  cv::Mat grid(gh, gw, CV_32F);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int i = 0; i < gw * gh; ++i) grid.at<float>(i) = normal(random);
  cv::Mat up;
  cv::resize(grid, up, size, 0.0, 0.0, cv::INTER_CUBIC);
  return up;
}

/// Multi-scale noise between two scales (metres), normalised to zero mean and unit std.
cv::Mat fractal_noise(cv::Size size, double texel_m, double finest_m, double coarsest_m,
                      std::mt19937& random) {
  cv::Mat sum = cv::Mat::zeros(size, CV_32F);
  const int octaves = 1 + static_cast<int>(std::floor(std::log2(coarsest_m / finest_m) + 1e-9));
  for (int octave = 0; octave < octaves; ++octave) {
    const double scale = coarsest_m * std::pow(0.5, octave);
    const double cells_x = size.width * texel_m / scale;
    const double cells_y = size.height * texel_m / scale;
    cv::scaleAdd(noise_octave(size, cells_x, cells_y, random),
                 std::pow(scale / finest_m, kOctaveExponent), sum, sum);
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(sum, mean, stddev);
  sum.convertTo(sum, CV_32F, 1.0 / std::max(stddev[0], 1e-9), -mean[0] / std::max(stddev[0], 1e-9));
  return sum;
}
}  // namespace

namespace {
struct Walk {
  double length_m;
  double width_m;
  double heading_noise_rad;  ///< per step: tortuosity
  double branch_probability;  ///< per step
};

cv::Point to_fixed(double x_texel, double y_texel) {
  return {static_cast<int>(std::lround(x_texel * (1 << kLineShift))),
          static_cast<int>(std::lround(y_texel * (1 << kLineShift)))};
}

/// Draws one random-walk vessel (and, once, its side branches) into an 8-bit mask.
void draw_walk(cv::Mat& mask, double texel_m, cv::Point2d start, double heading,
               const Walk& walk, int depth, std::mt19937& random) {
  std::normal_distribution<double> turn(0.0, walk.heading_noise_rad);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int steps = std::max(1, static_cast<int>(walk.length_m / kVesselStep_m));
  cv::Point2d p = start;
  for (int i = 0; i < steps; ++i) {
    const double taper = 1.0 - 0.5 * i / steps;  // vessels thin out along their course
    const cv::Point2d q = p + cv::Point2d(std::cos(heading), std::sin(heading)) *
                                  (kVesselStep_m / texel_m);
    const int thickness = std::max(1, static_cast<int>(std::lround(
                                          walk.width_m * taper / texel_m)));
    cv::line(mask, to_fixed(p.x, p.y), to_fixed(q.x, q.y), 255, thickness, cv::LINE_AA,
             kLineShift);
    if (depth == 0 && unit(random) < walk.branch_probability) {
      const Walk branch{walk.length_m * 0.4, walk.width_m * taper * 0.6,
                        walk.heading_noise_rad * 1.5, 0.0};
      const double side = unit(random) < 0.5 ? -1.0 : 1.0;
      draw_walk(mask, texel_m, q, heading + side * (0.4 + 0.6 * unit(random)), branch, 1,
                random);
    }
    p = q;
    heading += turn(random);
  }
}

cv::Mat vessel_mask(cv::Size size, double texel_m, int count, const Walk& typical,
                    std::mt19937& random) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  std::uniform_real_distribution<double> ux(0.0, size.width);
  std::uniform_real_distribution<double> uy(0.0, size.height);
  std::uniform_real_distribution<double> angle(0.0, kTwoPi);
  std::uniform_real_distribution<double> spread(0.6, 1.4);
  for (int i = 0; i < count; ++i) {
    Walk walk = typical;
    walk.length_m *= spread(random);
    walk.width_m *= spread(random);
    draw_walk(mask, texel_m, {ux(random), uy(random)}, angle(random), walk, 0, random);
  }
  cv::Mat soft;
  mask.convertTo(soft, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(soft, soft, cv::Size(0, 0), 0.8);  // soft vessel walls, not cut-outs
  return soft;
}
}  // namespace

namespace {
struct SpeckMasks {
  cv::Mat fat;
  cv::Mat dark;
};

SpeckMasks speck_masks(cv::Size size, const MacroTextureConfig& c, std::mt19937& random) {
  cv::Mat fat = cv::Mat::zeros(size, CV_8U);
  cv::Mat dark = cv::Mat::zeros(size, CV_8U);
  const double area_mm2 = c.extent_x_m * c.extent_y_m * 1e6;
  const int count = static_cast<int>(c.speck_density_per_mm2 * area_mm2);
  std::uniform_real_distribution<double> ux(0.0, size.width);
  std::uniform_real_distribution<double> uy(0.0, size.height);
  std::uniform_real_distribution<double> spread(0.6, 1.4);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    const cv::Point centre = to_fixed(ux(random), uy(random));
    const double radius_texel = 0.5 * c.speck_diameter_m * spread(random) / c.texel_m;
    const int radius = static_cast<int>(std::lround(radius_texel * (1 << kLineShift)));
    cv::circle(unit(random) < 0.6 ? fat : dark, centre, radius, 255, cv::FILLED, cv::LINE_AA,
               kLineShift);
  }
  SpeckMasks masks;
  fat.convertTo(masks.fat, CV_32F, 1.0 / 255.0);
  dark.convertTo(masks.dark, CV_32F, 1.0 / 255.0);
  return masks;
}

/// The random layers of the texture, each over the baked grid.
struct Layers {
  cv::Mat brightness;  ///< relative, around 1
  cv::Mat redness;     ///< relative, around 1
  cv::Mat large;       ///< vessel coverage in [0, 1]
  cv::Mat capillary;
  SpeckMasks specks;
};

cv::Vec3f lerp(const cv::Vec3f& a, const cv::Vec3f& b, float t) { return a + (b - a) * t; }

cv::Vec3f to_vec(const std::array<double, 3>& bgr) {
  return {static_cast<float>(bgr[0]), static_cast<float>(bgr[1]), static_cast<float>(bgr[2])};
}

/// Composites the layers texel by texel (one pass: the texture is megatexels).
cv::Mat composite(const Layers& l, const MacroTextureConfig& c) {
  cv::Mat albedo(l.brightness.size(), CV_32FC3);
  const cv::Vec3f base = to_vec(c.base_bgr), vessel = to_vec(c.vessel_bgr);
  const cv::Vec3f fat = to_vec(c.fat_speck_bgr), dark = to_vec(c.dark_speck_bgr);
  for (int y = 0; y < albedo.rows; ++y) {
    cv::Vec3f* out = albedo.ptr<cv::Vec3f>(y);
    for (int x = 0; x < albedo.cols; ++x) {
      const float b = l.brightness.at<float>(y, x);
      cv::Vec3f a = base * b;
      a[2] *= l.redness.at<float>(y, x);
      a = lerp(a, vessel * b, static_cast<float>(kLargeVesselOpacity) * l.large.at<float>(y, x));
      a = lerp(a, vessel * b, static_cast<float>(kCapillaryOpacity) * l.capillary.at<float>(y, x));
      a = lerp(a, fat * b, static_cast<float>(kSpeckOpacity) * l.specks.fat.at<float>(y, x));
      a = lerp(a, dark * b, static_cast<float>(kSpeckOpacity) * l.specks.dark.at<float>(y, x));
      for (int ch = 0; ch < 3; ++ch) out[x][ch] = std::clamp(a[ch], 0.0f, 1.0f);
    }
  }
  return albedo;
}
}  // namespace

MacroTexture::MacroTexture(const MacroTextureConfig& config) : config_(config) {
  validate(config_);
  std::mt19937 random(config_.seed);
  const cv::Size size(static_cast<int>(std::lround(config_.extent_x_m / config_.texel_m)) + 1,
                      static_cast<int>(std::lround(config_.extent_y_m / config_.texel_m)) + 1);
  const double t = config_.texel_m;
  Layers layers;
  layers.brightness =
      fractal_noise(size, t, config_.finest_noise_m, config_.coarsest_noise_m, random);
  layers.brightness.convertTo(layers.brightness, CV_32F, config_.noise_contrast, 1.0);
  layers.redness =
      fractal_noise(size, t, 4.0 * config_.finest_noise_m, config_.coarsest_noise_m, random);
  layers.redness.convertTo(layers.redness, CV_32F, config_.redness_variation, 1.0);
  const Walk large{0.025, config_.large_vessel_width_m, 0.10, 0.06};
  const Walk capillary{0.005, config_.capillary_width_m, 0.30, 0.0};
  layers.large = vessel_mask(size, t, config_.large_vessels, large, random);
  layers.capillary = vessel_mask(size, t, config_.capillaries, capillary, random);
  layers.specks = speck_masks(size, config_, random);
  albedo_ = composite(layers, config_);
  gloss_ = fractal_noise(size, t, 8.0 * config_.finest_noise_m, 0.5 * config_.coarsest_noise_m,
                         random);
  gloss_.convertTo(gloss_, CV_32F, config_.gloss_variation, config_.gloss_mean);
  gloss_ = cv::min(cv::max(gloss_, 0.0), 1.0);
  make_slopes(size, random);
}

void MacroTexture::make_slopes(cv::Size size, std::mt19937& random) {
  // A fine height field whose gradient tilts the shading normal: wet tissue's highlights
  // break up into speckles instead of one smooth lobe.
  const cv::Mat height = fractal_noise(size, config_.texel_m, 1.5e-4, 1.2e-3, random);
  cv::Mat dx, dy;
  cv::Sobel(height, dx, CV_32F, 1, 0, 3);
  cv::Sobel(height, dy, CV_32F, 0, 1, 3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(dx, mean, stddev);
  const double scale = config_.bump_slope / std::max(stddev[0], 1e-9);
  cv::merge(std::vector<cv::Mat>{dx * scale, dy * scale}, slope_);
}

MacroTexture::Sample MacroTexture::sample(double x_m, double y_m) const {
  if (!std::isfinite(x_m) || !std::isfinite(y_m)) x_m = y_m = 0.0;
  const double u = std::clamp((x_m + 0.5 * config_.extent_x_m) / config_.texel_m, 0.0,
                              albedo_.cols - 1.000001);
  const double v = std::clamp((y_m + 0.5 * config_.extent_y_m) / config_.texel_m, 0.0,
                              albedo_.rows - 1.000001);
  const int i = static_cast<int>(u);
  const int j = static_cast<int>(v);
  const float a = static_cast<float>(u - i);
  const float b = static_cast<float>(v - j);
  const cv::Vec3f* row0 = albedo_.ptr<cv::Vec3f>(j) + i;
  const cv::Vec3f* row1 = albedo_.ptr<cv::Vec3f>(j + 1) + i;
  const float* g0 = gloss_.ptr<float>(j) + i;
  const float* g1 = gloss_.ptr<float>(j + 1) + i;
  Sample s;
  s.bgr = (row0[0] * (1 - a) + row0[1] * a) * (1 - b) + (row1[0] * (1 - a) + row1[1] * a) * b;
  s.gloss = (g0[0] * (1 - a) + g0[1] * a) * (1 - b) + (g1[0] * (1 - a) + g1[1] * a) * b;
  const cv::Vec2f* d0 = slope_.ptr<cv::Vec2f>(j) + i;
  const cv::Vec2f* d1 = slope_.ptr<cv::Vec2f>(j + 1) + i;
  s.slope = (d0[0] * (1 - a) + d0[1] * a) * (1 - b) + (d1[0] * (1 - a) + d1[1] * a) * b;
  return s;
}

cv::Mat MacroTexture::albedo_bgr8() const {
  cv::Mat out;
  albedo_.convertTo(out, CV_8UC3, 255.0);
  return out;
}

}  // namespace endoscan::sim
