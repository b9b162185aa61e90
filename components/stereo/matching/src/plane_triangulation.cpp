#include "endoscan/stereo/plane_triangulation.hpp"

#include <cmath>
#include <cstdint>

namespace endoscan::stereo {

void PlaneTriangulation::build(const std::vector<SupportPoint>& points, cv::Size image_size) {
  triangles_.clear();
  planes_.clear();
  disparity_at_.create(image_size, CV_16SC1);
  disparity_at_.setTo(-1);
  // A margin around the image, so that points on its border are strictly inside.
  subdiv_.initDelaunay(cv::Rect(-1, -1, image_size.width + 2, image_size.height + 2));
  for (const SupportPoint& p : points) {
    if (p.u < 0 || p.u >= image_size.width || p.v < 0 || p.v >= image_size.height) {
      continue;
    }
    auto& slot = disparity_at_.at<std::int16_t>(p.v, p.u);
    if (slot >= 0) {
      continue;
    }
    slot = static_cast<std::int16_t>(p.d);
    subdiv_.insert(cv::Point2f(static_cast<float>(p.u), static_cast<float>(p.v)));
  }
  triangle_list_.clear();
  subdiv_.getTriangleList(triangle_list_);
  for (const cv::Vec6f& t : triangle_list_) {
    std::array<SupportPoint, 3> triangle;
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      const int u = static_cast<int>(std::lround(t[2 * k]));
      const int v = static_cast<int>(std::lround(t[2 * k + 1]));
      inside = inside && u >= 0 && u < image_size.width && v >= 0 && v < image_size.height;
      triangle[static_cast<std::size_t>(k)] = {u, v, inside ? disparity_at_.at<std::int16_t>(v, u) : 0};
    }
    DisparityPlane plane;
    if (inside && fit_plane(triangle, plane)) {
      triangles_.push_back(triangle);
      planes_.push_back(plane);
    }
  }
}

bool PlaneTriangulation::fit_plane(const std::array<SupportPoint, 3>& t, DisparityPlane& plane) {
  // Cramer's rule on the two edge vectors: d - d0 = a (u - u0) + b (v - v0).
  const double u1 = t[1].u - t[0].u, v1 = t[1].v - t[0].v, d1 = t[1].d - t[0].d;
  const double u2 = t[2].u - t[0].u, v2 = t[2].v - t[0].v, d2 = t[2].d - t[0].d;
  const double det = u1 * v2 - u2 * v1;
  if (std::abs(det) < 1e-9) {
    return false;
  }
  const double a = (d1 * v2 - d2 * v1) / det;
  const double b = (u1 * d2 - u2 * d1) / det;
  plane.a = static_cast<float>(a);
  plane.b = static_cast<float>(b);
  plane.c = static_cast<float>(t[0].d - a * t[0].u - b * t[0].v);
  return true;
}

void PlaneTriangulation::rasterise(cv::Mat& triangle_index) const {
  triangle_index.create(disparity_at_.size(), CV_32SC1);
  triangle_index.setTo(-1);
  for (std::size_t i = 0; i < triangles_.size(); ++i) {
    const cv::Point corners[3] = {{triangles_[i][0].u, triangles_[i][0].v},
                                  {triangles_[i][1].u, triangles_[i][1].v},
                                  {triangles_[i][2].u, triangles_[i][2].v}};
    cv::fillConvexPoly(triangle_index, corners, 3, cv::Scalar(static_cast<double>(i)), cv::LINE_8);
  }
}

}  // namespace endoscan::stereo
