#pragma once
/// @file surface_index.hpp
/// The reconstructed surface as a nearest-neighbour index, for laying points onto it along a
/// direction (the probe's axis).

#include "endoscan/core/status.hpp"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace endoscan::fusion {

/// One surface sample: a point and its unit normal (camera frame, metres).
struct SurfaceSample {
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
};

/// Options of SurfaceIndex::project(); the defaults suit the stereo reconstruction of the
/// laparoscope at 50-100 mm (0.1-0.3 mm between points, depth noise ~0.2 mm).
struct ProjectOptions {
  /// Surface samples averaged into the local plane, default 8 (range 1-64): a plane through
  /// their mean with their mean normal smooths the reconstruction's depth noise.
  int neighbours = 8;
  /// No surface sample within this distance of the point (mm), default 1: the point is off
  /// the reconstructed surface (a hole in it, or beyond its edge), and is not laid.
  double max_gap_mm = 1.0;
  /// The axis at more than this angle to the local normal (deg), default 75: the line would
  /// meet the plane far away, so the point is not laid.
  double max_incidence_deg = 75.0;
};

/// The surface points in a k-d tree (PCL's). project() moves a point along an axis onto the
/// local plane of the nearest samples: this is how a mosaic pixel, placed on the plane of the
/// probe's tip at the region's start, lands on the tissue under the probe. Built once per
/// surface; project() is const and may be called from several threads.
class SurfaceIndex {
 public:
  SurfaceIndex();
  ~SurfaceIndex();
  SurfaceIndex(SurfaceIndex&&) noexcept;
  SurfaceIndex& operator=(SurfaceIndex&&) noexcept;
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  /// Replaces the surface. An error (and an empty index) when there are no samples or one
  /// is not finite.
  core::Status build(const std::vector<SurfaceSample>& samples);
  bool empty() const;
  std::size_t size() const;

  /// `point` moved along `axis` (unit) onto the local surface plane; false when the surface
  /// is empty, no sample lies within max_gap_mm, or the axis grazes the plane.
  bool project(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, const ProjectOptions& options,
               Eigen::Vector3d* on_surface) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
  std::vector<SurfaceSample> samples_;
};

/// Ok, or an error naming the field out of range.
core::Status validate(const ProjectOptions& options);

}  // namespace endoscan::fusion
