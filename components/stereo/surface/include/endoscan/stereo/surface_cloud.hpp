#pragma once
/// @file surface_cloud.hpp
/// The reconstructed tissue surface as plain data (no PCL types in the interface, so users of
/// the surface do not compile PCL's headers).

#include <cstdint>
#include <vector>

namespace endoscan::stereo {

/// One surface point in the left rectified camera frame (metres), its unit normal turned
/// toward the camera, and the colour of the left image pixel it came from.
struct SurfacePoint {
  float x = 0.0F, y = 0.0F, z = 0.0F;
  float normal_x = 0.0F, normal_y = 0.0F, normal_z = 0.0F;
  std::uint8_t r = 0, g = 0, b = 0;
  int u_px = 0;  ///< column of the rectified left pixel the point came from
  int v_px = 0;  ///< row of that pixel
};

/// The points of one reconstruction, in row-major pixel order.
struct SurfaceCloud {
  std::vector<SurfacePoint> points;
};

}  // namespace endoscan::stereo
