// The fused cloud's files read back by PCL's own readers (pcl_io, linked by this test only):
// every point, its position and its intensity; an unwritable path is an error.
#include "endoscan/fusion/cloud_files.hpp"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

namespace {

using endoscan::fusion::FusedPoint;

std::vector<FusedPoint> some_points() {
  std::vector<FusedPoint> points;
  for (int i = 0; i < 1000; ++i) {
    FusedPoint p;
    p.xyz = Eigen::Vector3f(1e-4F * static_cast<float>(i), -2e-4F * static_cast<float>(i % 7), 0.07F);
    p.intensity = static_cast<std::uint8_t>(i % 256);
    points.push_back(p);
  }
  return points;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("endoscan_fused_" + std::to_string(::getpid()) + name)).string();
}

TEST(FusedCloudFiles, PclReadsThePcdBack) {
  const std::vector<FusedPoint> points = some_points();
  const std::string path = temp_path(".pcd");
  ASSERT_TRUE(endoscan::fusion::write_fused_pcd(path, points));
  pcl::PointCloud<pcl::PointXYZI> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(path, cloud), 0);
  ASSERT_EQ(cloud.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(cloud[i].getVector3fMap(), points[i].xyz);
    EXPECT_EQ(cloud[i].intensity, static_cast<float>(points[i].intensity));
  }
  std::filesystem::remove(path);
}

TEST(FusedCloudFiles, PclReadsThePlyBack) {
  const std::vector<FusedPoint> points = some_points();
  const std::string path = temp_path(".ply");
  ASSERT_TRUE(endoscan::fusion::write_fused_ply(path, points));
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  ASSERT_EQ(pcl::io::loadPLYFile(path, cloud), 0);
  ASSERT_EQ(cloud.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(cloud[i].getVector3fMap(), points[i].xyz);
    EXPECT_EQ(cloud[i].r, points[i].intensity);
    EXPECT_EQ(cloud[i].b, points[i].intensity);
  }
  std::filesystem::remove(path);
}

TEST(FusedCloudFiles, AnUnwritablePathIsAnError) {
  const auto s = endoscan::fusion::write_fused_ply("/nonexistent-folder/fused.ply", some_points());
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("cannot write"), std::string::npos);
  EXPECT_FALSE(endoscan::fusion::write_fused_pcd("/nonexistent-folder/fused.pcd", some_points()));
}

}  // namespace
