#pragma once
/// @file cloud_files.hpp
/// The fused cloud on disk: PLY (MeshLab, CloudCompare) and PCD (PCL).

#include "endoscan/core/status.hpp"
#include "endoscan/fusion/mosaic_fusion.hpp"

#include <string>
#include <vector>

namespace endoscan::fusion {

/// Binary little-endian PLY: x y z (float, metres, camera frame), red green blue (uchar, the
/// mosaic's grey) and intensity (uchar) per vertex. Written by hand, as the surface's PLY is:
/// PCL's writers live in pcl_io, which drags VTK into every binary that links it.
core::Status write_fused_ply(const std::string& path, const std::vector<FusedPoint>& points);

/// PCD v0.7, binary: FIELDS x y z intensity (float each; intensity 0-255), unorganised, the
/// layout of pcl::PointXYZI.
core::Status write_fused_pcd(const std::string& path, const std::vector<FusedPoint>& points);

}  // namespace endoscan::fusion
