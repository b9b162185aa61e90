#include "endoscan/sim/micro_texture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr int kTilePx = 8;  // render(): features are binned per tile of this many pixels

// Salts keep the per-kind hash streams independent for one seed.
constexpr std::uint64_t kSaltFibre = 0x6669627265ULL;
constexpr std::uint64_t kSaltCell = 0x63656c6cULL;
constexpr std::uint64_t kSaltPit = 0x706974ULL;

// splitmix64 finaliser: a counter-based generator, so a feature depends only on (seed, cell),
// never on the order in which cells are visited (a sequential engine could not give that).
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t cell_key(std::uint32_t seed, std::uint64_t salt, long i, long j) {
  std::uint64_t h = mix64((static_cast<std::uint64_t>(seed) << 32) ^ salt);
  h = mix64(h ^ static_cast<std::uint64_t>(i));
  return mix64(h ^ (static_cast<std::uint64_t>(j) * 0x9e3779b97f4a7c15ULL));
}

/// Uniform draws in [0, 1) from one cell's key.
class HashStream {
 public:
  explicit HashStream(std::uint64_t key) : state_(key) {}
  double uniform() {
    state_ = mix64(state_);
    return static_cast<double>(state_ >> 11) * 0x1.0p-53;
  }
  double uniform(double low, double high) { return low + (high - low) * uniform(); }

 private:
  std::uint64_t state_;
};

/// Smoothstep over [centre - soft, centre + soft]; `inv_width` = 1 / (2 soft), or 0 for a hard
/// step. Divisions dominate per-pixel cost, hence the precomputed reciprocal.
double soft_step(double x, double centre, double soft, double inv_width) {
  if (inv_width <= 0.0) return x < centre ? 0.0 : 1.0;
  const double t = std::clamp((x - centre + soft) * inv_width, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

double inverse_width(double soft) { return soft > 0.0 ? 0.5 / soft : 0.0; }

// A sine-like wave in [-1, 1] of period 1 made of two parabolas (C1), at a fraction of the
// cost of std::sin.
double parabolic_wave(double w) {
  const double f = w - std::floor(w);
  return f < 0.5 ? 16.0 * f * (0.5 - f) : -16.0 * (f - 0.5) * (1.0 - f);
}

// A periodic bump in [0, 1] (0 at integers, 1 at half-integers): a cosine's look without
// the cost of a cosine per pixel per fibre.
double periodic_bump(double w) {
  const double f = w - std::floor(w);
  return 4.0 * f * (1.0 - f);
}

/// Index of the cell of size 1 / inv_cell holding x (both query paths use this same formula).
long cell_index(double x, double inv_cell) { return static_cast<long>(std::floor(x * inv_cell)); }

// std::hypot guards against overflow we cannot have here, at several times the cost.
double length(double dx, double dy) { return std::sqrt(dx * dx + dy * dy); }

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("MicroTextureConfig." + field + ": " + why);
}

/// Axis-aligned tissue bounds of a pixel grid.
struct Bounds {
  double x0, y0, x1, y1;
};

Bounds map_bounds(const PixelToTissue& map, cv::Size size) {
  Bounds b{1e300, 1e300, -1e300, -1e300};
  for (double c : {0.0, size.width - 1.0}) {
    for (double r : {0.0, size.height - 1.0}) {
      const Eigen::Vector2d p = map.at(c, r);
      b = {std::min(b.x0, p.x()), std::min(b.y0, p.y()), std::max(b.x1, p.x()),
           std::max(b.y1, p.y())};
    }
  }
  return b;
}

/// Centre and covering radius (um) of one render tile.
struct Tile {
  Eigen::Vector2d centre_um;
  double radius_um;
  int col0, row0, col1, row1;
};

std::vector<Tile> make_tiles(const PixelToTissue& map, cv::Size size) {
  const double span = kTilePx;
  const double radius = 0.5 * std::max((span * map.d_col_um + span * map.d_row_um).norm(),
                                       (span * map.d_col_um - span * map.d_row_um).norm());
  std::vector<Tile> tiles;
  for (int r = 0; r < size.height; r += kTilePx) {
    for (int c = 0; c < size.width; c += kTilePx) {
      const int c1 = std::min(c + kTilePx, size.width);
      const int r1 = std::min(r + kTilePx, size.height);
      tiles.push_back({map.at(0.5 * (c + c1 - 1), 0.5 * (r + r1 - 1)), radius, c, r, c1, r1});
    }
  }
  return tiles;
}

// ---------------------------------------------------------------------------------------
// Fibrous

struct Fibre {
  double cx, cy;          // centre, um
  double cos_t, sin_t;    // direction of the fibre axis
  double half_length, half_width, curvature;
  double inv_taper, inv_half_width;
  double wave_amplitude, inv_wave_length, wave_phase;  // sideways meander of the axis
  double brightness, fibril_phase, inv_along_period, along_phase;
};

/// Fibres spawned per hashing cell; shared by the fibrous kind and the grid phantom's paper.
class FibreField {
 public:
  FibreField(const FibrousConfig& config, std::uint32_t seed) : config_(config), seed_(seed) {
    const double sag = 0.5 * config.max_curvature_per_um * std::pow(0.5 * config.length_max_um, 2);
    reach_um_ = 0.5 * config.length_max_um + 0.5 * config.width_max_um + sag + config.wave_amplitude_um;
    reach_cells_ = static_cast<long>(std::ceil(reach_um_ / config.cell_um));
    inv_cell_ = 1.0 / config.cell_um;
    inv_fibril_period_ = 1.0 / config.fibril_period_um;
  }

  template <class F>
  void for_each_fibre(long i, long j, F&& f) const {
    HashStream h(cell_key(seed_, kSaltFibre, i, j));
    const int n = poisson(h.uniform());
    for (int k = 0; k < n; ++k) f(make_fibre(h, i, j));
  }

  /// One fibre's brightness at fibre-frame coordinates: u along the axis, across = distance
  /// across the straight axis (before curvature and meander).
  double contribution(const Fibre& f, double u, double across) const {
    const double au = std::abs(u);
    if (au >= f.half_length) return 0.0;
    double v = across - 0.5 * f.curvature * u * u;
    if (std::abs(v) >= f.half_width + f.wave_amplitude) return 0.0;  // most pixels stop here
    v -= f.wave_amplitude * parabolic_wave(u * f.inv_wave_length + f.wave_phase);
    const double t = (f.half_length - au) * f.inv_taper;  // the ends taper to a point
    const double q = t < 1.0 ? v * f.inv_half_width / std::sqrt(t) : v * f.inv_half_width;
    if (q * q >= 1.0) return 0.0;
    const double fibril = 1.0 - config_.fibril_contrast * periodic_bump(v * inv_fibril_period_ + f.fibril_phase);
    const double along = 0.8 + 0.4 * periodic_bump(u * f.inv_along_period + f.along_phase);
    return f.brightness * std::sqrt(1.0 - q * q) * fibril * along;
  }

  double contribution_at(const Fibre& f, double x, double y) const {
    const double dx = x - f.cx, dy = y - f.cy;
    return contribution(f, f.cos_t * dx + f.sin_t * dy, -f.sin_t * dx + f.cos_t * dy);
  }

  // Overlapping fibres add up and saturate (g s / (1 + g s): an exp's shape, a division's cost).
  double combine(double sum) const {
    const double gs = config_.gain * sum;
    return config_.background + (1.0 - config_.background) * gs / (1.0 + gs);
  }

  double value(double x, double y) const {
    const long i0 = cell_index(x, inv_cell_);
    const long j0 = cell_index(y, inv_cell_);
    double sum = 0.0;
    for (long j = j0 - reach_cells_; j <= j0 + reach_cells_; ++j) {
      for (long i = i0 - reach_cells_; i <= i0 + reach_cells_; ++i) {
        for_each_fibre(i, j, [&](const Fibre& f) { sum += contribution_at(f, x, y); });
      }
    }
    return combine(sum);
  }

  // Fibre by fibre over each tile: the fibre-frame coordinates are affine in the pixel
  // indices, so they step by constant increments (equal to value() up to rounding, ~1e-12).
  void render(const PixelToTissue& map, cv::Size size, cv::Mat& out) const {
    const std::vector<Fibre> fibres = gather(map_bounds(map, size), frame_as_tile(map, size));
    out.create(size, CV_32F);
    std::vector<const Fibre*> near;
    double sums[kTilePx * kTilePx];
    for (const Tile& tile : make_tiles(map, size)) {
      fibres_near(fibres, tile, near);
      const int w = tile.col1 - tile.col0, h = tile.row1 - tile.row0;
      std::fill(sums, sums + static_cast<std::ptrdiff_t>(w) * h, 0.0);
      for (const Fibre* f : near) add_fibre(*f, map, tile, sums);
      for (int r = 0; r < h; ++r) {
        float* row = out.ptr<float>(tile.row0 + r) + tile.col0;
        for (int c = 0; c < w; ++c) row[c] = static_cast<float>(combine(sums[r * w + c]));
      }
    }
  }

 private:
  void add_fibre(const Fibre& f, const PixelToTissue& map, const Tile& tile, double* sums) const {
    const Eigen::Vector2d p = map.at(tile.col0, tile.row0);
    const double dx = p.x() - f.cx, dy = p.y() - f.cy;
    const double u0 = f.cos_t * dx + f.sin_t * dy, a0 = -f.sin_t * dx + f.cos_t * dy;
    const double du_c = f.cos_t * map.d_col_um.x() + f.sin_t * map.d_col_um.y();
    const double da_c = -f.sin_t * map.d_col_um.x() + f.cos_t * map.d_col_um.y();
    const double du_r = f.cos_t * map.d_row_um.x() + f.sin_t * map.d_row_um.y();
    const double da_r = -f.sin_t * map.d_row_um.x() + f.cos_t * map.d_row_um.y();
    const int w = tile.col1 - tile.col0, h = tile.row1 - tile.row0;
    for (int r = 0; r < h; ++r) {
      const double u = u0 + r * du_r, a = a0 + r * da_r;
      for (int c = 0; c < w; ++c) sums[r * w + c] += contribution(f, u + c * du_c, a + c * da_c);
    }
  }

  int poisson(double u) const {
    double p = std::exp(-config_.fibres_per_cell);
    double cdf = p;
    int n = 0;
    while (u > cdf && n < 16) {
      ++n;
      p *= config_.fibres_per_cell / n;
      cdf += p;
    }
    return n;
  }

  Fibre make_fibre(HashStream& h, long i, long j) const {
    Fibre f{};
    f.cx = (static_cast<double>(i) + h.uniform()) * config_.cell_um;
    f.cy = (static_cast<double>(j) + h.uniform()) * config_.cell_um;
    const double angle = kPi * h.uniform();
    f.cos_t = std::cos(angle);
    f.sin_t = std::sin(angle);
    f.half_length = 0.5 * h.uniform(config_.length_min_um, config_.length_max_um);
    f.half_width = 0.5 * h.uniform(config_.width_min_um, config_.width_max_um);
    f.inv_half_width = 1.0 / f.half_width;
    f.inv_taper = 1.0 / std::min(config_.taper_um, 0.5 * f.half_length);
    f.curvature = h.uniform(-1.0, 1.0) * config_.max_curvature_per_um;
    f.wave_amplitude = h.uniform(0.0, config_.wave_amplitude_um);
    f.inv_wave_length = 1.0 / h.uniform(config_.wave_length_min_um, config_.wave_length_max_um);
    f.wave_phase = h.uniform();
    f.brightness = h.uniform(0.6, 1.0);
    f.fibril_phase = h.uniform();
    f.inv_along_period = 1.0 / h.uniform(60.0, 150.0);
    f.along_phase = h.uniform();
    return f;
  }

  static Tile frame_as_tile(const PixelToTissue& map, cv::Size size) {
    const double w = size.width - 1.0, h = size.height - 1.0;
    const double radius = 0.5 * std::max((w * map.d_col_um + h * map.d_row_um).norm(),
                                         (w * map.d_col_um - h * map.d_row_um).norm());
    return {map.at(0.5 * w, 0.5 * h), radius + 1e-6, 0, 0, size.width, size.height};
  }

  // Cells visited in the same (row-major) order as value(), so sums add up alike; only
  // fibres that can reach the frame are kept.
  std::vector<Fibre> gather(const Bounds& b, const Tile& frame) const {
    std::vector<Fibre> fibres;
    const long i0 = cell_index(b.x0, inv_cell_) - reach_cells_;
    const long i1 = cell_index(b.x1, inv_cell_) + reach_cells_;
    const long j0 = cell_index(b.y0, inv_cell_) - reach_cells_;
    const long j1 = cell_index(b.y1, inv_cell_) + reach_cells_;
    for (long j = j0; j <= j1; ++j) {
      for (long i = i0; i <= i1; ++i) {
        for_each_fibre(i, j, [&](const Fibre& f) {
          if (may_touch(f, frame)) fibres.push_back(f);
        });
      }
    }
    return fibres;
  }

  // Conservative: keeps every fibre that can be non-zero somewhere in the tile. |grad v'| is
  // at most 1 + |curvature| * |u| along any path inside the tile.
  static bool may_touch(const Fibre& f, const Tile& t) {
    const double dx = t.centre_um.x() - f.cx;
    const double dy = t.centre_um.y() - f.cy;
    const double u = f.cos_t * dx + f.sin_t * dy;
    if (std::abs(u) > f.half_length + t.radius_um) return false;
    const double v = -f.sin_t * dx + f.cos_t * dy - 0.5 * f.curvature * u * u;
    const double slope = 1.0 + std::abs(f.curvature) * (f.half_length + 2.0 * t.radius_um);
    return std::abs(v) <= f.half_width + f.wave_amplitude + slope * t.radius_um + 1e-6;
  }

  static void fibres_near(const std::vector<Fibre>& fibres, const Tile& t, std::vector<const Fibre*>& near) {
    near.clear();
    for (const Fibre& f : fibres) {
      if (may_touch(f, t)) near.push_back(&f);
    }
  }

  FibrousConfig config_;
  std::uint32_t seed_;
  double reach_um_ = 0.0;
  long reach_cells_ = 1;
  double inv_cell_ = 1.0;
  double inv_fibril_period_ = 1.0;
};

}  // namespace

// ---------------------------------------------------------------------------------------

class MicroTexture::Field {
 public:
  virtual ~Field() = default;
  virtual double value(double x, double y) const = 0;
  virtual void render(const PixelToTissue& map, cv::Size size, cv::Mat& out) const = 0;
};

namespace {

class FibrousField final : public MicroTexture::Field {
 public:
  FibrousField(const FibrousConfig& config, std::uint32_t seed) : fibres_(config, seed) {}
  double value(double x, double y) const override { return fibres_.value(x, y); }
  void render(const PixelToTissue& map, cv::Size size, cv::Mat& out) const override {
    fibres_.render(map, size, out);
  }

 private:
  FibreField fibres_;
};

// ---------------------------------------------------------------------------------------
// Cellular

struct CellSite {
  double px, py;                 // feature point (Voronoi site), um
  double nucleus_x, nucleus_y;   // nucleus centre
  double nucleus_radius, nucleus_level, cytoplasm;
};

struct Pit {
  bool present;
  double cx, cy, radius;
};

class CellularField final : public MicroTexture::Field {
 public:
  CellularField(const CellularConfig& config, std::uint32_t seed, double soft_um)
      : config_(config),
        seed_(seed),
        soft_(soft_um),
        inv_soft_width_(inverse_width(soft_um)),
        inv_cell_(1.0 / config.cell_um),
        inv_pit_cell_(1.0 / config.pit_cell_um),
        inv_rim_(1.0 / config.pit_rim_um) {}

  // The two nearest sites over the 5x5 block: with jitter <= 0.8 no site outside it can be
  // nearer than the second nearest inside (2.1 cells at most), so this is the exact Voronoi.
  double value(double x, double y) const override {
    const long i0 = cell_index(x, inv_cell_);
    const long j0 = cell_index(y, inv_cell_);
    CellSite sites[25];
    Nearest nearest;
    for (long j = j0 - 2, k = 0; j <= j0 + 2; ++j) {
      for (long i = i0 - 2; i <= i0 + 2; ++i, ++k) {
        sites[k] = site(i, j);
        nearest.offer(sites[k], x, y);
      }
    }
    return shade(nearest, pit(cell_index(x, inv_pit_cell_), cell_index(y, inv_pit_cell_)), x, y);
  }

  // Per tile only the sites that can be among the two nearest somewhere in it are tried.
  void render(const PixelToTissue& map, cv::Size size, cv::Mat& out) const override {
    const Bounds b = map_bounds(map, size);
    const SiteCache sites(*this, b, inv_cell_, 4);
    const PitCache pits(*this, b);
    out.create(size, CV_32F);
    std::vector<const CellSite*> candidates;
    Nearest n;  // kept across pixels for its cached pair
    for (const Tile& tile : make_tiles(map, size)) {
      sites.candidates(tile, candidates);
      for (int r = tile.row0; r < tile.row1; ++r) {
        float* row = out.ptr<float>(r);
        for (int c = tile.col0; c < tile.col1; ++c) {
          const Eigen::Vector2d p = map.at(c, r);
          n.restart();
          for (const CellSite* s : candidates) n.offer(*s, p.x(), p.y());
          row[c] = static_cast<float>(shade(n, pits.at(p.x(), p.y()), p.x(), p.y()));
        }
      }
    }
  }

 private:
  /// The two nearest sites offered so far, in visiting order on ties; the sites live in the
  /// caller's storage.
  struct Nearest {
    double d1 = 1e300, d2 = 1e300;
    const CellSite* s1 = nullptr;
    const CellSite* s2 = nullptr;
    /// 1 / (2 |s2 - s1|), remembered for the last pair: neighbouring pixels share it.
    double inv_twice_gap() const {
      if (s1 != pair_s1 || s2 != pair_s2) {
        pair_s1 = s1;
        pair_s2 = s2;
        pair_inv = 0.5 / std::max(length(s2->px - s1->px, s2->py - s1->py), 1e-9);
      }
      return pair_inv;
    }
    void restart() {
      d1 = d2 = 1e300;
      s1 = s2 = nullptr;
    }
    mutable const CellSite* pair_s1 = nullptr;
    mutable const CellSite* pair_s2 = nullptr;
    mutable double pair_inv = 0.0;
    // Branch-free (conditional moves): which site wins is random, so branches mispredict.
    void offer(const CellSite& s, double x, double y) {
      const double d = (s.px - x) * (s.px - x) + (s.py - y) * (s.py - y);
      const bool first = d < d1, second = d < d2;
      s2 = first ? s1 : (second ? &s : s2);
      d2 = first ? d1 : (second ? d : d2);
      s1 = first ? &s : s1;
      d1 = first ? d : d1;
    }
  };

  /// Sites of a block of cells, computed once per frame (render() only).
  class SiteCache {
   public:
    SiteCache(const CellularField& field, const Bounds& b, double inv_cell, long margin)
        : inv_cell_(inv_cell) {
      i0_ = cell_index(b.x0, inv_cell) - margin;
      j0_ = cell_index(b.y0, inv_cell) - margin;
      nx_ = cell_index(b.x1, inv_cell) + margin + 1 - i0_;
      ny_ = cell_index(b.y1, inv_cell) + margin + 1 - j0_;
      for (long j = 0; j < ny_; ++j) {
        for (long i = 0; i < nx_; ++i) sites_.push_back(field.site(i0_ + i, j0_ + j));
      }
    }

    /// Sites that can be first or second nearest for a point within radius r of centre c:
    /// F2(p) <= F2(c) + r and d(p, s) >= d(c, s) - r, so d(c, s) <= F2(c) + 2 r. F2(c) is
    /// at most 2.1 cells and r well under one, so the 7x7 block around c holds them all.
    void candidates(const Tile& tile, std::vector<const CellSite*>& out) const {
      const double x = tile.centre_um.x(), y = tile.centre_um.y();
      const long ic = cell_index(x, inv_cell_) - i0_, jc = cell_index(y, inv_cell_) - j0_;
      Nearest n;
      for (long j = jc - 2; j <= jc + 2; ++j) {
        for (long i = ic - 2; i <= ic + 2; ++i) n.offer(at(i, j), x, y);
      }
      const double limit = std::pow(std::sqrt(n.d2) + 2.0 * tile.radius_um, 2);
      out.clear();
      for (long j = jc - 3; j <= jc + 3; ++j) {
        for (long i = ic - 3; i <= ic + 3; ++i) {
          const CellSite& s = at(i, j);
          if ((s.px - x) * (s.px - x) + (s.py - y) * (s.py - y) <= limit) out.push_back(&s);
        }
      }
    }

   private:
    const CellSite& at(long i, long j) const {
      return sites_[std::clamp(j, 0L, ny_ - 1) * nx_ + std::clamp(i, 0L, nx_ - 1)];
    }
    double inv_cell_;
    long i0_ = 0, j0_ = 0, nx_ = 0, ny_ = 0;
    std::vector<CellSite> sites_;
  };

  class PitCache {
   public:
    PitCache(const CellularField& field, const Bounds& b) : inv_cell_(field.inv_pit_cell_) {
      i0_ = cell_index(b.x0, inv_cell_);
      j0_ = cell_index(b.y0, inv_cell_);
      nx_ = cell_index(b.x1, inv_cell_) + 1 - i0_;
      const long ny = cell_index(b.y1, inv_cell_) + 1 - j0_;
      for (long j = 0; j < ny; ++j) {
        for (long i = 0; i < nx_; ++i) pits_.push_back(field.pit(i0_ + i, j0_ + j));
      }
    }
    const Pit& at(double x, double y) const {
      const long i = std::clamp(cell_index(x, inv_cell_) - i0_, 0L, nx_ - 1);
      const long j = std::clamp(cell_index(y, inv_cell_) - j0_, 0L,
                                static_cast<long>(pits_.size()) / nx_ - 1);
      return pits_[j * nx_ + i];
    }

   private:
    double inv_cell_;
    long i0_ = 0, j0_ = 0, nx_ = 1;
    std::vector<Pit> pits_;
  };

  CellSite site(long i, long j) const {
    HashStream h(cell_key(seed_, kSaltCell, i, j));
    CellSite s{};
    const double c = config_.cell_um;
    s.px = (static_cast<double>(i) + 0.5 + config_.jitter * (h.uniform() - 0.5)) * c;
    s.py = (static_cast<double>(j) + 0.5 + config_.jitter * (h.uniform() - 0.5)) * c;
    s.nucleus_x = s.px + h.uniform(-0.15, 0.15) * c;
    s.nucleus_y = s.py + h.uniform(-0.15, 0.15) * c;
    s.nucleus_radius = h.uniform(config_.nucleus_radius_min_um, config_.nucleus_radius_max_um);
    s.nucleus_level = config_.nucleus_brightness * h.uniform(0.8, 1.0);
    s.cytoplasm = h.uniform(config_.cytoplasm_min, config_.cytoplasm_max);
    return s;
  }

  // A pit stays inside the middle half of its cell, so only its own cell can reach a point.
  Pit pit(long i, long j) const {
    HashStream h(cell_key(seed_, kSaltPit, i, j));
    const double p = config_.pit_cell_um;
    Pit pit{};
    pit.present = h.uniform() < config_.pit_probability;
    pit.cx = (static_cast<double>(i) + 0.25 + 0.5 * h.uniform()) * p;
    pit.cy = (static_cast<double>(j) + 0.25 + 0.5 * h.uniform()) * p;
    pit.radius = h.uniform(config_.pit_radius_min_um, config_.pit_radius_max_um);
    return pit;
  }

  double shade(const Nearest& n, const Pit& pit, double x, double y) const {
    if (n.s1 == nullptr) return 0.0;  // no site in reach: cannot happen with jitter <= 0.8
    const CellSite& s = *n.s1;
    // Exact distance to the bisector of the two nearest sites: the Voronoi membrane.
    const double edge = (n.d2 - n.d1) * n.inv_twice_gap();
    const double half = 0.5 * config_.border_um;
    const double membrane = soft_step(edge, half, soft_, inv_soft_width_);
    const double ndx = x - s.nucleus_x, ndy = y - s.nucleus_y;
    const double outside = s.nucleus_radius + soft_;
    // Most of a cell is cytoplasm: skip the square root there.
    const double nucleus = ndx * ndx + ndy * ndy >= outside * outside
                               ? 0.0
                               : 1.0 - soft_step(length(ndx, ndy), s.nucleus_radius, soft_, inv_soft_width_);
    double v = s.cytoplasm + (s.nucleus_level - s.cytoplasm) * nucleus;
    v = config_.border_level + (v - config_.border_level) * membrane;
    return pit.present ? shade_pit(v, pit, x, y) : v;
  }

  double shade_pit(double v, const Pit& pit, double x, double y) const {
    const double reach = pit.radius + config_.pit_rim_um + soft_;
    if (std::abs(x - pit.cx) > reach || std::abs(y - pit.cy) > reach) return v;
    const double d = length(x - pit.cx, y - pit.cy);
    if (d > pit.radius + config_.pit_rim_um + soft_) return v;  // most pixels
    const double open = soft_step(d, pit.radius, soft_, inv_soft_width_);
    const double rim = d > pit.radius ? periodic_bump(0.5 * (d - pit.radius) * inv_rim_) : 0.0;
    const double bright = v + (1.0 - v) * 0.5 * rim;
    return config_.pit_level + (bright - config_.pit_level) * open;
  }

  CellularConfig config_;
  std::uint32_t seed_;
  double soft_, inv_soft_width_, inv_cell_, inv_pit_cell_, inv_rim_;
};

// ---------------------------------------------------------------------------------------
// Grid phantom

class GridField final : public MicroTexture::Field {
 public:
  GridField(const MicroTextureConfig& config)
      : config_(config.grid),
        paper_(config.fibrous, config.seed + 1),
        soft_(config.edge_softness_um),
        inv_soft_width_(inverse_width(config.edge_softness_um)),
        inv_pitch_(1.0 / config.grid.pitch_um) {}

  double value(double x, double y) const override { return shade(paper_.value(x, y), x, y); }

  // Tiles clear of every line and hole (both distances are 1-Lipschitz) only need the paper.
  void render(const PixelToTissue& map, cv::Size size, cv::Mat& out) const override {
    paper_.render(map, size, out);
    for (const Tile& tile : make_tiles(map, size)) {
      const bool clear = line_distance(tile.centre_um.x(), tile.centre_um.y()) >
                             0.5 * config_.line_width_um + soft_ + tile.radius_um &&
                         hole_distance(tile.centre_um.x(), tile.centre_um.y()) >
                             0.5 * config_.hole_diameter_um + soft_ + tile.radius_um;
      for (int r = tile.row0; r < tile.row1; ++r) {
        float* row = out.ptr<float>(r);
        for (int c = tile.col0; c < tile.col1; ++c) {
          const Eigen::Vector2d p = map.at(c, r);
          row[c] = static_cast<float>(clear ? paper_level(row[c]) : shade(row[c], p.x(), p.y()));
        }
      }
    }
  }

 private:
  // `paper` arrives as float from render() and as double from value(); rounding it to float in
  // both keeps the two paths alike.
  double paper_level(double paper) const {
    return config_.paper_base + (1.0 - config_.paper_base) * static_cast<float>(paper);
  }

  double line_distance(double x, double y) const {
    const double pitch = config_.pitch_um;
    const double lx = std::abs(x - config_.origin_x_um - pitch * std::floor((x - config_.origin_x_um) * inv_pitch_ + 0.5));
    const double ly = std::abs(y - config_.origin_y_um - pitch * std::floor((y - config_.origin_y_um) * inv_pitch_ + 0.5));
    return std::min(lx, ly);
  }

  double hole_distance(double x, double y) const {
    if (config_.hole_diameter_um <= 0.0) return 1e300;
    const Eigen::Vector2d hole = config_.hole_centre_um(
        cell_index(x - config_.origin_x_um, inv_pitch_), cell_index(y - config_.origin_y_um, inv_pitch_));
    return length(x - hole.x(), y - hole.y());
  }

  double shade(double paper, double x, double y) const {
    double v = paper_level(paper);
    const double ink = 1.0 - soft_step(line_distance(x, y), 0.5 * config_.line_width_um, soft_, inv_soft_width_);
    if (ink > 0.0) v = config_.line_level + (v - config_.line_level) * (1.0 - ink);
    const double inside = 1.0 - soft_step(hole_distance(x, y), 0.5 * config_.hole_diameter_um, soft_, inv_soft_width_);
    if (inside > 0.0) v = config_.hole_level + (v - config_.hole_level) * (1.0 - inside);
    return v;
  }

  GridConfig config_;
  FibreField paper_;
  double soft_, inv_soft_width_, inv_pitch_;
};

// ---------------------------------------------------------------------------------------
// Validation

void validate_fibrous(const FibrousConfig& f) {
  require(f.cell_um >= 5.0 && f.cell_um <= 10000.0, "fibrous.cell_um", "must be in [5, 10000]");
  require(f.fibres_per_cell >= 0.0 && f.fibres_per_cell <= 8.0, "fibrous.fibres_per_cell",
          "must be in [0, 8]");
  require(f.length_min_um > 0.0 && f.length_min_um <= f.length_max_um, "fibrous.length_min_um",
          "must be > 0 and <= length_max_um");
  require(f.length_max_um <= 20.0 * f.cell_um, "fibrous.length_max_um", "must be <= 20 * cell_um");
  require(f.width_min_um > 0.0 && f.width_min_um <= f.width_max_um, "fibrous.width_min_um",
          "must be > 0 and <= width_max_um");
  require(f.max_curvature_per_um >= 0.0 && f.max_curvature_per_um * f.length_max_um <= 1.0,
          "fibrous.max_curvature_per_um", "must be >= 0 and bend a fibre by at most 1 rad");
  require(f.taper_um > 0.0, "fibrous.taper_um", "must be > 0");
  require(f.wave_amplitude_um >= 0.0 && f.wave_amplitude_um <= f.cell_um, "fibrous.wave_amplitude_um",
          "must be in [0, cell_um]");
  require(f.wave_length_min_um > 0.0 && f.wave_length_min_um <= f.wave_length_max_um,
          "fibrous.wave_length_min_um", "must be > 0 and <= wave_length_max_um");
  require(f.fibril_period_um > 0.0, "fibrous.fibril_period_um", "must be > 0");
  require(f.fibril_contrast >= 0.0 && f.fibril_contrast <= 1.0, "fibrous.fibril_contrast",
          "must be in [0, 1]");
  require(f.background >= 0.0 && f.background < 1.0, "fibrous.background", "must be in [0, 1)");
  require(f.gain > 0.0, "fibrous.gain", "must be > 0");
}

void validate_cellular(const CellularConfig& c, double soft) {
  require(c.cell_um >= 2.0, "cellular.cell_um", "must be >= 2");
  require(c.jitter >= 0.0 && c.jitter <= 0.8, "cellular.jitter", "must be in [0, 0.8]");
  require(c.border_um >= 0.0 && c.border_um < c.cell_um, "cellular.border_um", "must be in [0, cell_um)");
  require(c.cytoplasm_min >= 0.0 && c.cytoplasm_min <= c.cytoplasm_max && c.cytoplasm_max <= 1.0,
          "cellular.cytoplasm_min", "need 0 <= cytoplasm_min <= cytoplasm_max <= 1");
  require(c.nucleus_radius_min_um >= 0.0 && c.nucleus_radius_min_um <= c.nucleus_radius_max_um,
          "cellular.nucleus_radius_min_um", "must be >= 0 and <= nucleus_radius_max_um");
  require(c.nucleus_brightness >= 0.0 && c.nucleus_brightness <= 1.0, "cellular.nucleus_brightness",
          "must be in [0, 1]");
  require(c.border_level >= 0.0 && c.border_level <= 1.0, "cellular.border_level", "must be in [0, 1]");
  require(c.pit_level >= 0.0 && c.pit_level <= 1.0, "cellular.pit_level", "must be in [0, 1]");
  require(c.pit_probability >= 0.0 && c.pit_probability <= 1.0, "cellular.pit_probability",
          "must be in [0, 1]");
  require(c.pit_radius_min_um >= 0.0 && c.pit_radius_min_um <= c.pit_radius_max_um,
          "cellular.pit_radius_min_um", "must be >= 0 and <= pit_radius_max_um");
  require(c.pit_rim_um > 0.0, "cellular.pit_rim_um", "must be > 0");
  require(c.pit_radius_max_um + c.pit_rim_um + soft <= 0.25 * c.pit_cell_um, "cellular.pit_cell_um",
          "must be >= 4 * (pit_radius_max_um + pit_rim_um + edge_softness_um)");
}

void validate_grid(const GridConfig& g) {
  require(g.pitch_um > 0.0, "grid.pitch_um", "must be > 0");
  require(g.line_width_um >= 0.0 && g.line_width_um < g.pitch_um, "grid.line_width_um",
          "must be in [0, pitch_um)");
  require(g.hole_diameter_um >= 0.0 && g.hole_diameter_um < g.pitch_um - g.line_width_um,
          "grid.hole_diameter_um", "must be >= 0 and fit inside a square");
  require(std::isfinite(g.origin_x_um) && std::isfinite(g.origin_y_um), "grid.origin_x_um",
          "must be finite");
  require(g.line_level >= 0.0 && g.line_level <= 1.0, "grid.line_level", "must be in [0, 1]");
  require(g.hole_level >= 0.0 && g.hole_level <= 1.0, "grid.hole_level", "must be in [0, 1]");
  require(g.paper_base >= 0.0 && g.paper_base <= 1.0, "grid.paper_base", "must be in [0, 1]");
}

std::shared_ptr<const MicroTexture::Field> make_field(const MicroTextureConfig& config) {
  require(config.edge_softness_um >= 0.0 && config.edge_softness_um <= 10.0, "edge_softness_um",
          "must be in [0, 10]");
  switch (config.kind) {
    case TextureKind::fibrous:
      validate_fibrous(config.fibrous);
      return std::make_shared<FibrousField>(config.fibrous, config.seed);
    case TextureKind::cellular:
      validate_cellular(config.cellular, config.edge_softness_um);
      return std::make_shared<CellularField>(config.cellular, config.seed, config.edge_softness_um);
    case TextureKind::grid:
      validate_fibrous(config.fibrous);
      validate_grid(config.grid);
      return std::make_shared<GridField>(config);
  }
  throw std::invalid_argument("MicroTextureConfig.kind: unknown texture kind");
}

}  // namespace

TextureKind texture_kind_from_string(const std::string& name) {
  if (name == "fibrous") return TextureKind::fibrous;
  if (name == "cellular") return TextureKind::cellular;
  if (name == "grid") return TextureKind::grid;
  throw std::invalid_argument("texture kind '" + name + "': expected fibrous, cellular or grid");
}

std::string to_string(TextureKind kind) {
  switch (kind) {
    case TextureKind::fibrous: return "fibrous";
    case TextureKind::cellular: return "cellular";
    case TextureKind::grid: return "grid";
  }
  return "unknown";
}

Eigen::Vector2d GridConfig::hole_centre_um(long i, long j) const {
  return {origin_x_um + (static_cast<double>(i) + 0.5) * pitch_um,
          origin_y_um + (static_cast<double>(j) + 0.5) * pitch_um};
}

MicroTexture::MicroTexture(const MicroTextureConfig& config)
    : config_(config), field_(make_field(config)) {}

double MicroTexture::value(double x_um, double y_um) const {
  if (!std::isfinite(x_um) || !std::isfinite(y_um)) {
    throw std::invalid_argument("MicroTexture::value: coordinates must be finite");
  }
  return field_->value(x_um, y_um);
}

void MicroTexture::render(const PixelToTissue& map, cv::Size size, cv::Mat& out) const {
  if (size.width <= 0 || size.height <= 0 || size.area() > 64 * 1024 * 1024) {
    throw std::invalid_argument("MicroTexture::render: size must be positive and <= 64 Mpx");
  }
  if (!map.origin_um.allFinite() || !map.d_col_um.allFinite() || !map.d_row_um.allFinite()) {
    throw std::invalid_argument("MicroTexture::render: map must be finite");
  }
  field_->render(map, size, out);
}

}  // namespace endoscan::sim
