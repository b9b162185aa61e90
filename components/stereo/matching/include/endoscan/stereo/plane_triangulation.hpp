#pragma once
/// @file plane_triangulation.hpp
/// ELAS step 4: Delaunay triangulation of the support points, one disparity plane per triangle.

#include "endoscan/stereo/support_point_matcher.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <vector>

namespace endoscan::stereo {

/// Disparity plane d = a u + b v + c over one triangle.
struct DisparityPlane {
  float a = 0.0F;
  float b = 0.0F;
  float c = 0.0F;
  float at(float u, float v) const { return a * u + b * v + c; }
};

/// Triangulates support points (cv::Subdiv2D) in one image's pixel coordinates and fits each
/// triangle's plane through its three vertices. rasterise() writes, per pixel, the index of
/// the triangle covering it (-1 outside the hull), which is how dense matching finds its
/// prior. Points sharing a pixel keep the first. Keeps its buffers between calls.
class PlaneTriangulation {
 public:
  void build(const std::vector<SupportPoint>& points, cv::Size image_size);
  void rasterise(cv::Mat& triangle_index) const;

  const std::vector<std::array<SupportPoint, 3>>& triangles() const { return triangles_; }
  const std::vector<DisparityPlane>& planes() const { return planes_; }

 private:
  static bool fit_plane(const std::array<SupportPoint, 3>& t, DisparityPlane& plane);

  cv::Subdiv2D subdiv_;
  cv::Mat disparity_at_;  ///< CV_16S, -1 where no point
  std::vector<cv::Vec6f> triangle_list_;
  std::vector<std::array<SupportPoint, 3>> triangles_;
  std::vector<DisparityPlane> planes_;
};

}  // namespace endoscan::stereo
