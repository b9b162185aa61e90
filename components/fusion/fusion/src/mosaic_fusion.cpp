#include "endoscan/fusion/mosaic_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace endoscan::fusion {
namespace {

constexpr double kMPerUm = 1e-6;

// The two indices' low 32 bits side by side (unsigned: shifting a negative index is undefined).
std::int64_t node_key(long i, long j) {
  const auto hi = static_cast<std::uint64_t>(static_cast<std::uint32_t>(i));
  const auto lo = static_cast<std::uint64_t>(static_cast<std::uint32_t>(j));
  return static_cast<std::int64_t>((hi << 32U) | lo);
}

bool same_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return a.matrix().isApprox(b.matrix(), 1e-12);
}

}  // namespace

core::Status validate(const FusionOptions& options) {
  if (options.stride_px < 1 || options.stride_px > 64) {
    return core::Status::error("fusion: stride_px = " + std::to_string(options.stride_px) + " is outside [1, 64]");
  }
  if (options.min_intensity < 0 || options.min_intensity > 255) {
    return core::Status::error("fusion: min_intensity = " + std::to_string(options.min_intensity) +
                               " is outside [0, 255]");
  }
  if (options.max_points_per_region < 1000 || options.max_points_per_region > 20'000'000) {
    return core::Status::error("fusion: max_points_per_region = " + std::to_string(options.max_points_per_region) +
                               " is outside [1000, 20000000]");
  }
  if (!std::isfinite(options.lattice_um) || options.lattice_um < 1.0 || options.lattice_um > 500.0) {
    return core::Status::error("fusion: lattice_um = " + std::to_string(options.lattice_um) + " is outside [1, 500]");
  }
  return validate(options.project);
}

core::Status MosaicFusion::configure(const FusionOptions& options) {
  if (core::Status s = validate(options); !s) return s;
  options_ = options;
  caches_.clear();
  return core::Status::ok();
}

core::Status MosaicFusion::set_surface(const std::vector<SurfaceSample>& samples) {
  SurfaceIndex index;
  if (core::Status s = index.build(samples); !s) return s;
  surface_ = std::move(index);
  caches_.clear();
  return core::Status::ok();
}

core::Status MosaicFusion::check(const MosaicView& view) const {
  const std::string region = "fusion: region '" + view.region_id + "': ";
  if (surface_.empty()) return core::Status::error(region + "no surface yet: waiting for /surface/points");
  if (!view.origin_known) return core::Status::error(region + "the mosaic has no origin pose yet");
  if (view.image.empty() || view.image.type() != CV_8UC1) {
    return core::Status::error(region + "the mosaic image is empty or not 8-bit grey");
  }
  if (!std::isfinite(view.um_per_px) || view.um_per_px <= 0.0) {
    return core::Status::error(region + "the mosaic's um_per_pixel is not positive");
  }
  if (!view.T_camera_image.matrix().allFinite() || !std::isfinite(view.origin_px.x) ||
      !std::isfinite(view.origin_px.y)) {
    return core::Status::error(region + "the origin pose or pixel is not finite");
  }
  return core::Status::ok();
}

// The configured stride, raised until the image's pixels fit max_points_per_region.
int MosaicFusion::stride_for(const cv::Mat& image) const {
  const auto pixels = static_cast<double>(image.total());
  const double per_region = static_cast<double>(options_.max_points_per_region);
  const int needed = static_cast<int>(std::ceil(std::sqrt(pixels / per_region)));
  return std::max(options_.stride_px, needed);
}

MosaicFusion::Cache& MosaicFusion::cache_for(const MosaicView& view) {
  Cache& cache = caches_[view.region_id];
  const double lattice_px = std::max(1.0, std::round(options_.lattice_um / view.um_per_px));
  if (cache.lattice_px != lattice_px || cache.um_per_px != view.um_per_px ||
      !same_pose(cache.T_camera_image, view.T_camera_image)) {
    cache.node_xyz.clear();
    cache.lattice_px = lattice_px;
    cache.um_per_px = view.um_per_px;
    cache.T_camera_image = view.T_camera_image;
  }
  return cache;
}

// Node (i, j) on the plane of the region's first frame (z_I = 0), then along z_I (the probe's
// axis at the start) onto the surface.
Eigen::Vector3f MosaicFusion::node(const MosaicView& view, long i, long j, Cache* cache, FusionUpdate* result) {
  const std::int64_t key = node_key(i, j);
  auto it = cache->node_xyz.find(key);
  if (it != cache->node_xyz.end()) return it->second;
  const double step_m = cache->lattice_px * view.um_per_px * kMPerUm;
  const Eigen::Vector3d in_image_m(static_cast<double>(i) * step_m, static_cast<double>(j) * step_m, 0.0);
  Eigen::Vector3d on_surface;
  const bool laid = surface_.project(view.T_camera_image * in_image_m, view.T_camera_image.linear().col(2),
                                     options_.project, &on_surface);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  ++result->projected;
  return cache->node_xyz.emplace(key, laid ? on_surface.cast<float>() : Eigen::Vector3f(nan, nan, nan)).first->second;
}

// Bilinear between the four lattice nodes around the pixel; off the surface if one of them is.
bool MosaicFusion::surface_point(const MosaicView& view, const Eigen::Vector2d& from_origin_px, Cache* cache,
                                 FusionUpdate* result, Cell* cell, Eigen::Vector3f* xyz) {
  const Eigen::Vector2d q = from_origin_px / cache->lattice_px;
  const auto i = static_cast<long>(std::floor(q.x()));
  const auto j = static_cast<long>(std::floor(q.y()));
  const auto fx = static_cast<float>(q.x() - static_cast<double>(i));
  const auto fy = static_cast<float>(q.y() - static_cast<double>(j));
  if (i != cell->i || j != cell->j) {
    cell->a = node(view, i, j, cache, result);
    cell->b = node(view, i + 1, j, cache, result);
    cell->c = node(view, i, j + 1, cache, result);
    cell->d = node(view, i + 1, j + 1, cache, result);
    cell->i = i;
    cell->j = j;
  }
  *xyz = (1.0F - fy) * ((1.0F - fx) * cell->a + fx * cell->b) + fy * ((1.0F - fx) * cell->c + fx * cell->d);
  return xyz->allFinite();
}

core::Status MosaicFusion::update(const MosaicView& view, FusionUpdate* result) {
  if (core::Status s = check(view); !s) return s;
  FusionUpdate update;
  update.stride_px = stride_for(view.image);
  Cache& cache = cache_for(view);
  std::vector<FusedPoint> points;
  points.reserve(view.image.total() / static_cast<std::size_t>(update.stride_px * update.stride_px));
  for (int v = 0; v < view.image.rows; v += update.stride_px) {
    const std::uint8_t* row = view.image.ptr<std::uint8_t>(v);
    Cell cell;
    for (int u = 0; u < view.image.cols; u += update.stride_px) {
      if (row[u] < options_.min_intensity || row[u] == 0) continue;
      FusedPoint p;
      p.intensity = row[u];
      if (!surface_point(view, Eigen::Vector2d(u - view.origin_px.x, v - view.origin_px.y), &cache, &update, &cell, &p.xyz)) {
        ++update.off_surface;
        continue;
      }
      points.push_back(p);
    }
  }
  update.points = points.size();
  points_[view.region_id] = std::move(points);
  if (result != nullptr) *result = update;
  return core::Status::ok();
}

void MosaicFusion::remove(const std::string& region_id) {
  points_.erase(region_id);
  caches_.erase(region_id);
}

void MosaicFusion::clear() {
  points_.clear();
  caches_.clear();
}

std::vector<FusedPoint> MosaicFusion::points() const {
  std::size_t total = 0;
  for (const auto& [region, points] : points_) total += points.size();
  std::vector<FusedPoint> all;
  all.reserve(total);
  for (const auto& [region, points] : points_) all.insert(all.end(), points.begin(), points.end());
  return all;
}

}  // namespace endoscan::fusion
