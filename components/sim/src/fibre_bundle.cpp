#include "endoscan/sim/fibre_bundle.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kFwhmToSigma = 1.0 / 2.3548200450309493;

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("FibreBundleConfig." + field + ": " + why);
}

void validate(const FibreBundleConfig& c) {
  require(c.width_px >= 16 && c.width_px <= 8192, "width_px", "must be in [16, 8192]");
  require(c.height_px >= 16 && c.height_px <= 8192, "height_px", "must be in [16, 8192]");
  require(c.disc_diameter_px >= 8.0 &&
              c.disc_diameter_px <= std::hypot(c.width_px, c.height_px),
          "disc_diameter_px", "must be >= 8 and fit the frame's diagonal");
  require(c.core_count >= 100 && c.core_count <= 2000000, "core_count", "must be in [100, 2e6]");
  require(c.position_jitter >= 0.0 && c.position_jitter <= 0.5, "position_jitter", "must be in [0, 0.5]");
  require(c.domain_size_spacings >= 2.0 && c.domain_size_spacings <= 1000.0, "domain_size_spacings",
          "must be in [2, 1000]");
  require(c.domain_spacing_cv >= 0.0 && c.domain_spacing_cv <= 0.2, "domain_spacing_cv", "must be in [0, 0.2]");
  require(c.core_diameter_fraction > 0.05 && c.core_diameter_fraction <= 1.5,
          "core_diameter_fraction", "must be in (0.05, 1.5]");
  require(c.core_size_cv >= 0.0 && c.core_size_cv <= 0.5, "core_size_cv", "must be in [0, 0.5]");
  require(c.transmission_cv >= 0.0 && c.transmission_cv <= 1.0, "transmission_cv", "must be in [0, 1]");
  require(c.cladding_level >= 0.0 && c.cladding_level <= 1.0, "cladding_level", "must be in [0, 1]");
  require(c.vignetting >= 0.0 && c.vignetting < 1.0, "vignetting", "must be in [0, 1)");
  require(c.edge_rolloff_px >= 0.0, "edge_rolloff_px", "must be >= 0");
  require(c.relax_iterations >= 0 && c.relax_iterations <= 100, "relax_iterations", "must be in [0, 100]");
  require(c.supersample >= 1 && c.supersample <= 8, "supersample", "must be in [1, 8]");
}

/// Draws a Gaussian spot of peak `peak` and standard deviation `sigma` (canvas pixels); cores
/// cannot overlap, so where two spots meet the brighter one wins (no bright seams).
void splat(cv::Mat& canvas, double x, double y, double sigma, double peak) {
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  const int cx = static_cast<int>(std::lround(x));
  const int cy = static_cast<int>(std::lround(y));
  float gx[64];
  for (int k = -radius; k <= radius; ++k) {
    gx[k + radius] = static_cast<float>(std::exp(-0.5 * std::pow((cx + k - x) / sigma, 2)));
  }
  for (int j = std::max(0, cy - radius); j <= std::min(canvas.rows - 1, cy + radius); ++j) {
    const float gy = static_cast<float>(peak * std::exp(-0.5 * std::pow((j - y) / sigma, 2)));
    float* row = canvas.ptr<float>(j);
    for (int i = std::max(0, cx - radius); i <= std::min(canvas.cols - 1, cx + radius); ++i) {
      row[i] = std::max(row[i], gy * gx[i - cx + radius]);
    }
  }
}

}  // namespace

namespace detail {

/// One lattice domain: a Voronoi cell of the domain sites with its own orientation and spacing.
struct Domain {
  double site_x, site_y;
  double cos_t, sin_t;
  double spacing;
  double offset_u, offset_v;  // lattice phase, in lattice units
};

/// Domain sites on a jittered grid of pitch `pitch` covering [x0, x1] x [y0, y1].
class DomainGrid {
 public:
  DomainGrid(std::mt19937& rng, double x0, double y0, double x1, double y1, double pitch,
             double spacing, double spacing_cv)
      : x0_(x0), y0_(y0), pitch_(pitch) {
    nx_ = static_cast<int>(std::ceil((x1 - x0) / pitch)) + 1;
    ny_ = static_cast<int>(std::ceil((y1 - y0) / pitch)) + 1;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        const double angle = unit(rng) * kPi / 3.0;
        const double sx = x0 + (i + 0.5 + 0.8 * (unit(rng) - 0.5)) * pitch;
        const double sy = y0 + (j + 0.5 + 0.8 * (unit(rng) - 0.5)) * pitch;
        const double s = spacing * std::max(0.5, 1.0 + spacing_cv * normal(rng));
        domains_.push_back({sx, sy, std::cos(angle), std::sin(angle), s, unit(rng), unit(rng)});
      }
    }
  }
  const std::vector<Domain>& domains() const { return domains_; }

  /// Index of the domain whose site is nearest (x, y); sites move by < 0.4 pitch, so the
  /// 3x3 neighbourhood of the grid cell holds it.
  int nearest(double x, double y) const {
    const int ci = static_cast<int>(std::floor((x - x0_) / pitch_));
    const int cj = static_cast<int>(std::floor((y - y0_) / pitch_));
    int best = -1;
    double best_d = 1e300;
    for (int j = std::max(0, cj - 1); j <= std::min(ny_ - 1, cj + 1); ++j) {
      for (int i = std::max(0, ci - 1); i <= std::min(nx_ - 1, ci + 1); ++i) {
        const Domain& d = domains_[j * nx_ + i];
        const double dist = std::pow(d.site_x - x, 2) + std::pow(d.site_y - y, 2);
        if (dist < best_d) {
          best_d = dist;
          best = j * nx_ + i;
        }
      }
    }
    return best;
  }

 private:
  double x0_, y0_, pitch_;
  int nx_ = 0, ny_ = 0;
  std::vector<Domain> domains_;
};

}  // namespace detail

using detail::Domain;
using detail::DomainGrid;

FibreBundle::FibreBundle(const FibreBundleConfig& config) : config_(config) {
  validate(config);
  const double radius = 0.5 * config.disc_diameter_px;
  // Hexagonal density is 2 / (sqrt(3) a^2) cores per px^2.
  spacing_px_ = std::sqrt(2.0 * kPi * radius * radius / (std::sqrt(3.0) * config.core_count));
  require(spacing_px_ * config.core_diameter_fraction * config.supersample * kFwhmToSigma * 3.0 < 30.0,
          "core_count", "too few cores: a core would span more than the splat window");
  place_cores();
  draw_response();
}

void FibreBundle::place_cores() {
  std::mt19937 rng(config_.seed);
  const double cx = 0.5 * (config_.width_px - 1);
  const double cy = 0.5 * (config_.height_px - 1);
  const double radius = 0.5 * config_.disc_diameter_px;
  const double pitch = config_.domain_size_spacings * spacing_px_;
  const DomainGrid grid(rng, cx - radius - pitch, cy - radius - pitch, cx + radius + pitch,
                        cy + radius + pitch, pitch, spacing_px_, config_.domain_spacing_cv);
  for (std::size_t k = 0; k < grid.domains().size(); ++k) {
    const Domain& d = grid.domains()[k];
    if (std::hypot(d.site_x - cx, d.site_y - cy) > radius + 1.5 * pitch) continue;
    add_domain_cores(d, static_cast<int>(k), grid, rng);
  }
  for (int i = 0; i < config_.relax_iterations; ++i) relax();
}

// Springs toward the spacing between near neighbours heal the domain seams the way fibres
// settle when a bundle is drawn: overlaps open up, gaps close, orientations stay.
void FibreBundle::relax() {
  const double a = spacing_px_;
  const double cell = 1.4 * a;  // spring range
  const int nx = static_cast<int>(std::ceil(config_.width_px / cell)) + 1;
  const int ny = static_cast<int>(std::ceil(config_.height_px / cell)) + 1;
  auto bin_of = [&](const FibreCore& c) {
    return std::pair<int, int>(std::clamp(static_cast<int>(c.x_px / cell), 0, nx - 1),
                               std::clamp(static_cast<int>(c.y_px / cell), 0, ny - 1));
  };
  std::vector<std::vector<int>> bins(static_cast<std::size_t>(nx) * ny);
  for (int k = 0; k < static_cast<int>(cores_.size()); ++k) {
    const auto [i, j] = bin_of(cores_[k]);
    bins[j * nx + i].push_back(k);
  }
  std::vector<cv::Point2f> step(cores_.size());
  for (int k = 0; k < static_cast<int>(cores_.size()); ++k) {
    const auto [ci, cj] = bin_of(cores_[k]);
    for (int j = std::max(0, cj - 1); j <= std::min(ny - 1, cj + 1); ++j) {
      for (int i = std::max(0, ci - 1); i <= std::min(nx - 1, ci + 1); ++i) {
        for (int other : bins[j * nx + i]) step[k] += spring(cores_[k], cores_[other], a);
      }
    }
  }
  move_inside_disc(step);
}

cv::Point2f FibreBundle::spring(const FibreCore& core, const FibreCore& other, double spacing) {
  const double ex = core.x_px - other.x_px, ey = core.y_px - other.y_px;
  const double d = std::sqrt(ex * ex + ey * ey);
  if (d >= 1.4 * spacing || d < 1e-9) return {0.0f, 0.0f};  // also skips the core itself
  const double push = 0.12 * (spacing - d) / d;
  return {static_cast<float>(push * ex), static_cast<float>(push * ey)};
}

void FibreBundle::move_inside_disc(const std::vector<cv::Point2f>& step) {
  const double cx = 0.5 * (config_.width_px - 1), cy = 0.5 * (config_.height_px - 1);
  const double radius = 0.5 * config_.disc_diameter_px - 0.3 * spacing_px_;
  for (std::size_t k = 0; k < cores_.size(); ++k) {
    double x = cores_[k].x_px + step[k].x - cx, y = cores_[k].y_px + step[k].y - cy;
    const double r = std::hypot(x, y);
    if (r > radius) {
      x *= radius / r;
      y *= radius / r;
    }
    cores_[k].x_px = static_cast<float>(x + cx);
    cores_[k].y_px = static_cast<float>(y + cy);
  }
}

void FibreBundle::add_domain_cores(const Domain& d, int index, const DomainGrid& grid,
                                   std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const double cx = 0.5 * (config_.width_px - 1);
  const double cy = 0.5 * (config_.height_px - 1);
  const double radius = 0.5 * config_.disc_diameter_px;
  const double reach = 1.2 * config_.domain_size_spacings * d.spacing;  // > site jitter + cell
  const int extent = static_cast<int>(std::ceil(reach / (0.8 * d.spacing)));
  for (int m = -extent; m <= extent; ++m) {
    for (int n = -extent; n <= extent; ++n) {
      // Lattice point in the domain frame (basis (1, 0) and (1/2, sqrt(3)/2), times spacing).
      const double u = (n + d.offset_u + 0.5 * (m + d.offset_v)) * d.spacing;
      const double v = 0.8660254037844386 * (m + d.offset_v) * d.spacing;
      const double x = d.site_x + d.cos_t * u - d.sin_t * v + config_.position_jitter * d.spacing * normal(rng);
      const double y = d.site_y + d.sin_t * u + d.cos_t * v + config_.position_jitter * d.spacing * normal(rng);
      const double size = std::max(0.2, 1.0 + config_.core_size_cv * normal(rng));
      const double transmission = std::max(0.0, 1.0 + config_.transmission_cv * normal(rng));
      if (std::hypot(x - cx, y - cy) >= radius || grid.nearest(x, y) != index) continue;
      cores_.push_back({static_cast<float>(x), static_cast<float>(y),
                        static_cast<float>(size * config_.core_diameter_fraction * d.spacing),
                        static_cast<float>(transmission)});
    }
  }
}

void FibreBundle::draw_response() {
  const int ss = config_.supersample;
  cv::Mat canvas(config_.height_px * ss, config_.width_px * ss, CV_32F, cv::Scalar(0));
  draw_cladding(canvas);
  for (const FibreCore& core : cores_) {
    splat(canvas, (core.x_px + 0.5) * ss - 0.5, (core.y_px + 0.5) * ss - 0.5,
          core.diameter_px * static_cast<float>(ss) * kFwhmToSigma, core.transmission);
  }
  cv::resize(canvas, response_, cv::Size(config_.width_px, config_.height_px), 0, 0, cv::INTER_AREA);
  apply_falloff();
}

// Cladding leak inside the disc only, per sub-pixel, so the rim comes out area-antialiased.
void FibreBundle::draw_cladding(cv::Mat& canvas) const {
  const int ss = config_.supersample;
  const double radius = 0.5 * config_.disc_diameter_px;
  const double cx = 0.5 * (config_.width_px - 1), cy = 0.5 * (config_.height_px - 1);
  for (int j = 0; j < canvas.rows; ++j) {
    float* row = canvas.ptr<float>(j);
    const double dy = (j + 0.5) / ss - 0.5 - cy;
    for (int i = 0; i < canvas.cols; ++i) {
      const double dx = (i + 0.5) / ss - 0.5 - cx;
      if (dx * dx + dy * dy < radius * radius) row[i] = static_cast<float>(config_.cladding_level);
    }
  }
}

// Vignetting and the rim's roll-off, the disc mask, then unit mean over the central half.
void FibreBundle::apply_falloff() {
  const double radius = 0.5 * config_.disc_diameter_px;
  const double cx = 0.5 * (config_.width_px - 1), cy = 0.5 * (config_.height_px - 1);
  const double band = config_.edge_rolloff_px;
  disc_mask_ = cv::Mat(response_.size(), CV_8U, cv::Scalar(0));
  double sum = 0.0;
  long count = 0;
  for (int j = 0; j < response_.rows; ++j) {
    float* row = response_.ptr<float>(j);
    for (int i = 0; i < response_.cols; ++i) {
      const double r = std::hypot(i - cx, j - cy);
      double falloff = 1.0 - config_.vignetting * std::pow(std::min(r / radius, 1.0), 2);
      if (band > 0.0 && r > radius - band) falloff *= 1.0 - 0.5 * std::min(1.0, (r - radius + band) / band);
      row[i] = static_cast<float>(row[i] * falloff);
      if (r < radius) disc_mask_.at<std::uint8_t>(j, i) = 255;
      if (r < 0.5 * radius) {
        sum += row[i];
        ++count;
      }
    }
  }
  response_ *= count > 0 && sum > 0.0 ? static_cast<double>(count) / sum : 1.0;
}

void FibreBundle::apply(cv::Mat& signal) const {
  if (signal.type() != CV_32F || signal.size() != response_.size()) {
    throw std::invalid_argument("FibreBundle::apply: signal must be CV_32F of the bundle's size");
  }
  cv::multiply(signal, response_, signal);
}

}  // namespace endoscan::sim
