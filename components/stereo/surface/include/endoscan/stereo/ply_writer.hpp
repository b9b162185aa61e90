#pragma once
/// @file ply_writer.hpp
/// PLY export of a surface cloud.

#include "endoscan/core/status.hpp"
#include "endoscan/stereo/surface_cloud.hpp"

#include <string>

namespace endoscan::stereo {

/// Writes binary little-endian PLY with x y z nx ny nz (float) and red green blue (uchar)
/// per vertex, the layout MeshLab, CloudCompare and PCL's reader take. Written by hand
/// because PCL's writer lives in pcl_io, which drags VTK into every binary that links it.
core::Status write_ply(const std::string& path, const SurfaceCloud& cloud);

/// Reads back what write_ply wrote (for tests and tools; not a general PLY reader).
core::Status read_ply(const std::string& path, SurfaceCloud* cloud);

}  // namespace endoscan::stereo
