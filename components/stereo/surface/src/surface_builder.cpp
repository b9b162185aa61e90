#include "endoscan/stereo/surface_builder.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <string>

namespace endoscan::stereo {
namespace {

core::Status field_error(const std::string& field, const std::string& reason) {
  return core::Status::error("surface." + field + ": " + reason);
}

cv::Vec3b colour_at(const cv::Mat& image, int row, int col) {
  if (image.type() == CV_8UC3) return image.at<cv::Vec3b>(row, col);
  const std::uint8_t grey = image.at<std::uint8_t>(row, col);
  return {grey, grey, grey};
}

}  // namespace

SurfaceBuilder::SurfaceBuilder(const SurfaceOptions& options) : options_(options) {}

core::Status SurfaceBuilder::validate(const SurfaceOptions& options) {
  if (options.stride_px < 1 || options.stride_px > 16) return field_error("stride_px", "must be 1..16");
  if (!(options.depth_min_m > 0.0) || !(options.depth_max_m > options.depth_min_m)) {
    return field_error("depth_min_m", "need 0 < depth_min_m < depth_max_m");
  }
  if (!(options.normal_radius_m > 0.0) || options.normal_radius_m > 0.1) {
    return field_error("normal_radius_m", "must be in (0, 0.1] m");
  }
  if (options.normal_min_neighbours < 3) return field_error("normal_min_neighbours", "must be >= 3");
  return core::Status::ok();
}

core::Status SurfaceBuilder::build(const cv::Mat& disparity_px, const cv::Mat& left_rect,
                                   const cv::Matx44d& Q, SurfaceCloud* cloud) const {
  if (core::Status valid = validate(options_); !valid) return valid;
  if (disparity_px.empty() || disparity_px.type() != CV_32FC1) {
    return core::Status::error("surface: the disparity must be a non-empty CV_32F image");
  }
  if (left_rect.size() != disparity_px.size() ||
      (left_rect.type() != CV_8UC3 && left_rect.type() != CV_8UC1)) {
    return core::Status::error("surface: the left image must be bgr8 or mono8 and the size of the disparity");
  }
  cv::Mat xyz;
  cv::reprojectImageTo3D(disparity_px, xyz, cv::Mat(Q), false, CV_32F);
  cloud->points.clear();
  collect_points(xyz, disparity_px, left_rect, cloud);
  estimate_normals(cloud);
  return core::Status::ok();
}

void SurfaceBuilder::collect_points(const cv::Mat& xyz, const cv::Mat& disparity_px,
                                    const cv::Mat& left_rect, SurfaceCloud* cloud) const {
  const int stride = options_.stride_px;
  for (int row = 0; row < xyz.rows; row += stride) {
    for (int col = 0; col < xyz.cols; col += stride) {
      if (!(disparity_px.at<float>(row, col) > 0.0F)) continue;
      const cv::Vec3f& p = xyz.at<cv::Vec3f>(row, col);
      if (!std::isfinite(p[2]) || p[2] < options_.depth_min_m || p[2] > options_.depth_max_m) continue;
      const cv::Vec3b bgr = colour_at(left_rect, row, col);
      SurfacePoint point;
      point.x = p[0];
      point.y = p[1];
      point.z = p[2];
      point.b = bgr[0];
      point.g = bgr[1];
      point.r = bgr[2];
      point.u_px = col;
      point.v_px = row;
      cloud->points.push_back(point);
    }
  }
}

void SurfaceBuilder::estimate_normals(SurfaceCloud* cloud) const {
  if (cloud->points.empty()) return;
  pcl::PointCloud<pcl::PointXYZ>::Ptr input(new pcl::PointCloud<pcl::PointXYZ>);
  input->points.reserve(cloud->points.size());
  for (const SurfacePoint& p : cloud->points) input->points.emplace_back(p.x, p.y, p.z);
  input->width = static_cast<std::uint32_t>(input->points.size());
  input->height = 1;
  pcl::search::KdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(input);
  // NormalEstimation's own per-point steps (pcl::computePointNormal: the least-squares plane
  // of the neighbourhood, then the flip toward the viewpoint), with one radius search a
  // point that also gives the neighbour count the fit needs.
  std::vector<int> indices;
  std::vector<float> distances;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < cloud->points.size(); ++i) {
    const int found = tree.radiusSearch(input->points[i], options_.normal_radius_m, indices, distances);
    if (found < options_.normal_min_neighbours) continue;
    Eigen::Vector4f plane;
    float curvature = 0.0F;
    if (!pcl::computePointNormal(*input, indices, plane, curvature) || !std::isfinite(plane[0])) continue;
    const pcl::PointXYZ& q = input->points[i];
    pcl::flipNormalTowardsViewpoint(q, 0.0F, 0.0F, 0.0F, plane[0], plane[1], plane[2]);  // the scope's centre
    SurfacePoint point = cloud->points[i];
    point.normal_x = plane[0];
    point.normal_y = plane[1];
    point.normal_z = plane[2];
    cloud->points[kept++] = point;
  }
  cloud->points.resize(kept);
}

cv::Matx44d make_q_matrix(double f_px, double cx_px, double cy_px, double cx_right_px,
                          double baseline_m) {
  return {1.0, 0.0, 0.0, -cx_px,
          0.0, 1.0, 0.0, -cy_px,
          0.0, 0.0, 0.0, f_px,
          0.0, 0.0, 1.0 / baseline_m, -(cx_px - cx_right_px) / baseline_m};
}

}  // namespace endoscan::stereo
