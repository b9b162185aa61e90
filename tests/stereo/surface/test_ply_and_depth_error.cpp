// PLY export round trip and the depth-error statistics.
#include "endoscan/stereo/depth_error.hpp"
#include "endoscan/stereo/ply_writer.hpp"
#include "endoscan/stereo/surface_builder.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

namespace endoscan::stereo {
namespace {

std::string temp_path(const std::string& name) {
  return "/tmp/endoscan_ply_" + std::to_string(getpid()) + "_" + name;
}

TEST(Ply, RoundTripKeepsEveryField) {
  SurfaceCloud cloud;
  for (int i = 0; i < 100; ++i) {
    SurfacePoint p;
    p.x = 0.001F * static_cast<float>(i);
    p.y = -0.5F;
    p.z = 0.07F + 1e-6F * static_cast<float>(i);
    p.normal_z = -1.0F;
    p.r = static_cast<std::uint8_t>(i);
    p.g = 200;
    p.b = 7;
    cloud.points.push_back(p);
  }
  const std::string path = temp_path("round.ply");
  ASSERT_TRUE(write_ply(path, cloud));
  SurfaceCloud back;
  ASSERT_TRUE(read_ply(path, &back));
  ASSERT_EQ(back.points.size(), cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    EXPECT_EQ(back.points[i].x, cloud.points[i].x);
    EXPECT_EQ(back.points[i].z, cloud.points[i].z);
    EXPECT_EQ(back.points[i].normal_z, -1.0F);
    EXPECT_EQ(back.points[i].r, cloud.points[i].r);
    EXPECT_EQ(back.points[i].g, 200);
  }
  std::ifstream in(path);
  std::string first, second;
  std::getline(in, first);
  std::getline(in, second);
  EXPECT_EQ(first, "ply");
  EXPECT_EQ(second, "format binary_little_endian 1.0");
  std::remove(path.c_str());
}

TEST(Ply, UnwritableOrTruncatedFilesAreErrors) {
  EXPECT_FALSE(write_ply("/nonexistent_dir/x.ply", SurfaceCloud{}));
  const std::string path = temp_path("cut.ply");
  std::ofstream(path) << "ply\nformat binary_little_endian 1.0\nelement vertex 10\nend_header\nabc";
  SurfaceCloud back;
  const core::Status status = read_ply(path, &back);
  EXPECT_NE(status.message().find("truncated"), std::string::npos) << status.message();
  std::remove(path.c_str());
}

TEST(DepthError, ReportsBiasMaeAndDensity) {
  cv::Mat truth(10, 10, CV_32F, cv::Scalar(0.07F));
  cv::Mat estimate = truth + 0.001F;            // 1 mm too far everywhere...
  estimate(cv::Rect(0, 0, 10, 5)) -= 0.002F;    // ...and 1 mm too near in the top half
  estimate.at<float>(9, 9) = 0.0F;              // one hole
  truth.at<float>(0, 0) = 0.0F;                 // one pixel without truth
  const DepthErrorStats stats = depth_error(estimate, truth);
  EXPECT_EQ(stats.pixels_compared, 98);
  EXPECT_NEAR(stats.density, 98.0 / 99.0, 1e-12);
  EXPECT_NEAR(stats.mae_mm, 1.0, 1e-3);
  EXPECT_NEAR(stats.rms_mm, 1.0, 1e-3);
  EXPECT_NEAR(stats.bias_mm, 1.0 * (49.0 - 49.0) / 98.0, 1e-3);
  EXPECT_NEAR(stats.mae_std_mm, 0.0, 1e-2);
}

TEST(DepthError, DepthFromDisparityInvertsTheQMatrix) {
  const cv::Matx44d Q = make_q_matrix(800.0, 360.0, 288.0, 350.0, 0.005);
  cv::Mat disparity(4, 4, CV_32F, cv::Scalar(60.0F));
  disparity.at<float>(0, 0) = 0.0F;
  const cv::Mat z = depth_from_disparity(disparity, Q);
  EXPECT_EQ(z.at<float>(0, 0), 0.0F);
  EXPECT_NEAR(z.at<float>(1, 1), 800.0 * 0.005 / (60.0 - 10.0), 1e-6);
}

}  // namespace
}  // namespace endoscan::stereo
