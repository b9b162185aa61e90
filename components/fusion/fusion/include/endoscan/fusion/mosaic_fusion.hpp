#pragma once
/// @file mosaic_fusion.hpp
/// Multi-scale fusion: each region's pCLE mosaic laid onto the reconstructed surface as a
/// point cloud, one point per mosaic pixel, through T_C^I = T_C^M0 T_M0^D T_D^I.

#include "endoscan/core/status.hpp"
#include "endoscan/fusion/surface_index.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

namespace endoscan::fusion {

/// A region's mosaic as /mosaic/image + /mosaic/info (or a saved PNG + YAML) give it.
struct MosaicView {
  std::string region_id;
  cv::Mat image;                  ///< CV_8UC1, 0 = not imaged
  double um_per_px = 0.0;         ///< of this image (a reduced preview has a larger one)
  cv::Point2d origin_px;          ///< the mosaic frame's origin in the image (column, row)
  Eigen::Isometry3d T_camera_image = Eigen::Isometry3d::Identity();  ///< T_C^I
  bool origin_known = false;      ///< false until the mosaicker has the region's origin pose
};

/// One fused point: on the surface (camera frame, metres) with its mosaic intensity.
struct FusedPoint {
  Eigen::Vector3f xyz = Eigen::Vector3f::Zero();
  std::uint8_t intensity = 0;
};

/// Options of MosaicFusion, with the defaults the fusion3d component uses.
struct FusionOptions {
  /// Every this many mosaic pixels along each axis, default 1 (one point per pixel; range
  /// 1-64). The component raises it per region so that a region stays within
  /// max_points_per_region.
  int stride_px = 1;
  /// Pixels darker than this are not imaged tissue (0 = never imaged), default 1 (range 0-255).
  int min_intensity = 1;
  /// At most this many points per region, default 500000 (range 1000-20000000): the stride
  /// grows to keep within it (a 2048 px preview has 4.2 M pixels).
  std::size_t max_points_per_region = 500000;
  /// Pixels are laid by bilinear interpolation between the surface positions of a lattice
  /// this far apart in the mosaic frame (um), default 25 (range 1-500): a surface sampled
  /// every 0.1-0.3 mm and curved over millimetres is flat at that scale (the sag of 25 um on a
  /// 10 mm radius is 0.01 um), and one search per node instead of per pixel is ~250x cheaper.
  double lattice_um = 25.0;
  ProjectOptions project;
};

/// Ok, or an error naming the field out of range.
core::Status validate(const FusionOptions& options);

/// What one update of a region did.
struct FusionUpdate {
  std::size_t points = 0;         ///< in the region after the update
  std::size_t projected = 0;      ///< lattice nodes searched on the surface by this update (not cached)
  std::size_t off_surface = 0;    ///< imaged pixels with no surface under them
  int stride_px = 1;              ///< the stride used
};

/// The fused regions, updated as their mosaics grow. A pixel is laid on the surface between
/// the four nodes of a lattice in the mosaic frame around it; each region keeps its nodes'
/// surface positions (the mosaic frame does not move as the canvas grows), so an update
/// searches the surface only for the nodes new since the last one. A new surface, origin pose
/// or scale drops that cache. Not thread-safe.
class MosaicFusion {
 public:
  /// Validates and takes the options; on error nothing changes.
  core::Status configure(const FusionOptions& options);
  const FusionOptions& options() const { return options_; }

  /// The surface every region is laid onto; drops every region's cached positions.
  core::Status set_surface(const std::vector<SurfaceSample>& samples);
  bool has_surface() const { return !surface_.empty(); }

  /// Lays `view` onto the surface as region view.region_id (replacing its earlier points).
  /// Errors, the region's points unchanged: no surface yet, no origin pose yet, an empty or
  /// non-8-bit image, a scale that is not positive, a non-finite pose.
  core::Status update(const MosaicView& view, FusionUpdate* result);
  /// Forgets a region.
  void remove(const std::string& region_id);
  void clear();

  /// Every region's points, regions in name order.
  std::vector<FusedPoint> points() const;
  const std::map<std::string, std::vector<FusedPoint>>& regions() const { return points_; }

 private:
  struct Cache {
    Eigen::Isometry3d T_camera_image = Eigen::Isometry3d::Identity();
    double um_per_px = 0.0;
    double lattice_px = 0.0;
    /// Lattice node (i, j) of the mosaic frame -> on the surface, or NaN when nothing is under it.
    std::unordered_map<std::int64_t, Eigen::Vector3f> node_xyz;
  };

  /// The lattice cell of the last pixel laid and its four nodes' positions, so that a row of
  /// pixels looks the nodes up once per cell.
  struct Cell {
    long i = std::numeric_limits<long>::min();
    long j = 0;
    Eigen::Vector3f a, b, c, d;
  };

  core::Status check(const MosaicView& view) const;
  int stride_for(const cv::Mat& image) const;
  Cache& cache_for(const MosaicView& view);
  Eigen::Vector3f node(const MosaicView& view, long i, long j, Cache* cache, FusionUpdate* result);
  bool surface_point(const MosaicView& view, const Eigen::Vector2d& from_origin_px, Cache* cache,
                     FusionUpdate* result, Cell* cell, Eigen::Vector3f* xyz);

  FusionOptions options_;
  SurfaceIndex surface_;
  std::map<std::string, Cache> caches_;
  std::map<std::string, std::vector<FusedPoint>> points_;
};

}  // namespace endoscan::fusion
