#include "endoscan/fusion/surface_index.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <string>

namespace endoscan::fusion {
namespace {

constexpr double kMmPerM = 1e3;
constexpr double kPi = 3.14159265358979323846;

core::Status check_range(const char* key, double value, double low, double high) {
  if (std::isfinite(value) && value >= low && value <= high) return core::Status::ok();
  return core::Status::error(std::string("fusion: ") + key + " = " + std::to_string(value) + " is outside [" +
                             std::to_string(low) + ", " + std::to_string(high) + "]");
}

}  // namespace

struct SurfaceIndex::Tree {
  pcl::search::KdTree<pcl::PointXYZ> search;
};

SurfaceIndex::SurfaceIndex() = default;
SurfaceIndex::~SurfaceIndex() = default;
SurfaceIndex::SurfaceIndex(SurfaceIndex&&) noexcept = default;
SurfaceIndex& SurfaceIndex::operator=(SurfaceIndex&&) noexcept = default;

core::Status validate(const ProjectOptions& options) {
  if (options.neighbours < 1 || options.neighbours > 64) {
    return core::Status::error("fusion: neighbours = " + std::to_string(options.neighbours) + " is outside [1, 64]");
  }
  if (core::Status s = check_range("max_gap_mm", options.max_gap_mm, 0.01, 100.0); !s) return s;
  return check_range("max_incidence_deg", options.max_incidence_deg, 0.0, 89.0);
}

core::Status SurfaceIndex::build(const std::vector<SurfaceSample>& samples) {
  tree_.reset();
  samples_.clear();
  if (samples.empty()) return core::Status::error("fusion: the surface has no points: reconstruct it first");
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(samples.size());
  for (const SurfaceSample& s : samples) {
    if (!s.point.allFinite() || !s.normal.allFinite()) {
      return core::Status::error("fusion: a surface point or normal is not finite");
    }
    cloud->push_back(pcl::PointXYZ(s.point.x(), s.point.y(), s.point.z()));
  }
  auto tree = std::make_unique<Tree>();
  tree->search.setInputCloud(cloud);
  tree_ = std::move(tree);
  samples_ = samples;
  return core::Status::ok();
}

bool SurfaceIndex::empty() const { return samples_.empty(); }
std::size_t SurfaceIndex::size() const { return samples_.size(); }

// The plane through the neighbours' mean with their mean normal: the axis meets it at
// point + t axis, t = (mean - point) . n / (axis . n).
bool SurfaceIndex::project(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, const ProjectOptions& options,
                           Eigen::Vector3d* on_surface) const {
  if (!tree_ || !point.allFinite()) return false;
  std::vector<int> indices;
  std::vector<float> squared_m2;
  const pcl::PointXYZ query(static_cast<float>(point.x()), static_cast<float>(point.y()),
                            static_cast<float>(point.z()));
  if (tree_->search.nearestKSearch(query, options.neighbours, indices, squared_m2) <= 0) return false;
  const double max_gap_m = options.max_gap_mm / kMmPerM;
  if (squared_m2.front() > max_gap_m * max_gap_m) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (const int i : indices) {
    mean += samples_[static_cast<std::size_t>(i)].point.cast<double>();
    normal += samples_[static_cast<std::size_t>(i)].normal.cast<double>();
  }
  mean /= static_cast<double>(indices.size());
  if (normal.norm() < 1e-9) return false;
  normal.normalize();
  const double cos_incidence = axis.dot(normal);
  if (std::abs(cos_incidence) < std::cos(options.max_incidence_deg * kPi / 180.0)) return false;
  *on_surface = point + ((mean - point).dot(normal) / cos_incidence) * axis;
  return true;
}

}  // namespace endoscan::fusion
