// ELAS steps 4-8 on hand-made inputs: planes, candidate grid, LR check, gaps, speckles.
#include "endoscan/stereo/disparity_grid.hpp"
#include "endoscan/stereo/plane_triangulation.hpp"
#include "endoscan/stereo/post_processor.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace endoscan::stereo {
namespace {

TEST(PlaneTriangulation, PlanesInterpolateTheirVertices) {
  // Points on d = 5 + 0.1 u + 0.2 v (integers at multiples of 10).
  std::vector<SupportPoint> points;
  for (int v = 0; v <= 100; v += 50) {
    for (int u = 0; u <= 100; u += 50) {
      points.push_back({u, v, 5 + u / 10 + v / 5});
    }
  }
  PlaneTriangulation triangulation;
  triangulation.build(points, {101, 101});
  ASSERT_EQ(triangulation.triangles().size(), 8U);
  for (const DisparityPlane& plane : triangulation.planes()) {
    EXPECT_NEAR(plane.a, 0.1F, 1e-5F);
    EXPECT_NEAR(plane.b, 0.2F, 1e-5F);
    EXPECT_NEAR(plane.c, 5.0F, 1e-4F);
  }
  cv::Mat index;
  triangulation.rasterise(index);
  EXPECT_EQ(cv::countNonZero(index < 0), 0);  // the hull is the whole image
}

TEST(PlaneTriangulation, PixelsOutsideTheHullHaveNoTriangle) {
  const std::vector<SupportPoint> points{{20, 20, 3}, {80, 20, 3}, {50, 80, 3}};
  PlaneTriangulation triangulation;
  triangulation.build(points, {100, 100});
  cv::Mat index;
  triangulation.rasterise(index);
  EXPECT_EQ(index.at<int>(40, 50), 0);
  EXPECT_EQ(index.at<int>(5, 5), -1);
  EXPECT_EQ(index.at<int>(90, 50), -1);
}

TEST(DisparityGrid, CellsListDilatedCandidates) {
  DisparityGrid grid;
  grid.build({{5, 5, 10}, {45, 5, 30}}, {100, 60}, 20, 0, 100);
  int count = 0;
  const std::int16_t* list = grid.candidates(25, 5, count);  // cell (1, 0): both neighbours
  ASSERT_EQ(count, 6);
  EXPECT_EQ(std::vector<int>(list, list + count), (std::vector<int>{9, 10, 11, 29, 30, 31}));
  grid.candidates(85, 55, count);  // far from both
  EXPECT_EQ(count, 0);
  grid.build({{5, 5, 0}}, {100, 60}, 20, 0, 100);
  list = grid.candidates(5, 5, count);  // d - 1 is outside the range
  EXPECT_EQ(std::vector<int>(list, list + count), (std::vector<int>{0, 1}));
}

TEST(PostProcessor, LeftRightCheckKeepsConsistentPixelsOnly) {
  ElasParameters p;
  p.lr_threshold = 2;
  PostProcessor post(p);
  cv::Mat left(1, 40, CV_32FC1, cv::Scalar(10.0F));
  cv::Mat right(1, 40, CV_32FC1, cv::Scalar(11.0F));
  left.at<float>(0, 30) = 20.0F;  // right(10) says 11: inconsistent
  right.at<float>(0, 5) = 3.0F;   // left(8) says 10: inconsistent
  post.left_right_check(left, right);
  EXPECT_EQ(left.at<float>(0, 25), 10.0F);
  EXPECT_EQ(left.at<float>(0, 30), PostProcessor::kInvalid);
  EXPECT_EQ(left.at<float>(0, 5), PostProcessor::kInvalid);  // u - d < 0
  EXPECT_EQ(right.at<float>(0, 5), PostProcessor::kInvalid);
  EXPECT_EQ(right.at<float>(0, 20), 11.0F);
  EXPECT_EQ(right.at<float>(0, 35), PostProcessor::kInvalid);  // u + d outside
}

TEST(PostProcessor, GapsAreInterpolatedUpToTheWidth) {
  ElasParameters p;
  p.ipol_gap_width = 3;
  PostProcessor post(p);
  cv::Mat d(1, 20, CV_32FC1, cv::Scalar(PostProcessor::kInvalid));
  d.at<float>(0, 0) = 10.0F;
  d.at<float>(0, 4) = 12.0F;   // gap of 3 between similar ends: mean
  d.at<float>(0, 8) = 30.0F;   // gap of 3 to a much larger end: the smaller (background)
  d.at<float>(0, 13) = 31.0F;  // gap of 4: too wide
  post.interpolate_gaps(d);
  EXPECT_FLOAT_EQ(d.at<float>(0, 2), 11.0F);
  EXPECT_FLOAT_EQ(d.at<float>(0, 6), 12.0F);
  EXPECT_EQ(d.at<float>(0, 10), PostProcessor::kInvalid);
}

TEST(PostProcessor, SmallSpecklesAreRemoved) {
  ElasParameters p;
  p.speckle_size = 50;
  PostProcessor post(p);
  cv::Mat d(40, 40, CV_32FC1, cv::Scalar(10.0F));
  d(cv::Rect(5, 5, 4, 4)).setTo(25.0F);    // 16 px island: removed
  d(cv::Rect(20, 20, 10, 10)).setTo(40.0F);  // 100 px: kept
  post.remove_speckles(d);
  EXPECT_EQ(d.at<float>(6, 6), PostProcessor::kInvalid);
  EXPECT_EQ(d.at<float>(25, 25), 40.0F);
  EXPECT_EQ(d.at<float>(2, 2), 10.0F);
}

TEST(PostProcessor, AdaptiveMeanSmoothsButKeepsEdges) {
  ElasParameters p;
  PostProcessor post(p);
  cv::Mat d(20, 20, CV_32FC1, cv::Scalar(10.0F));
  d.colRange(10, 20).setTo(30.0F);
  d.at<float>(5, 5) = 11.0F;
  post.adaptive_mean(d);
  EXPECT_EQ(d.at<float>(5, 9), 10.0F) << "no weight across the 20 px edge";
  EXPECT_EQ(d.at<float>(5, 10), 30.0F);
  EXPECT_GT(d.at<float>(5, 5), 10.0F);
  EXPECT_LT(d.at<float>(5, 5), 10.5F);
}

}  // namespace
}  // namespace endoscan::stereo

namespace endoscan::stereo {
namespace {

TEST(PostProcessor, MedianIgnoresInvalidPixels) {
  ElasParameters p;
  PostProcessor post(p);
  cv::Mat d(10, 10, CV_32FC1);
  cv::RNG(9).fill(d, cv::RNG::UNIFORM, 0.0, 50.0);
  d.at<float>(4, 4) = PostProcessor::kInvalid;
  d.at<float>(0, 0) = PostProcessor::kInvalid;
  const cv::Mat before = d.clone();
  post.median(d);
  auto reference = [&](int u, int v) {
    std::vector<float> values;
    for (int r = std::max(0, v - 1); r <= std::min(9, v + 1); ++r) {
      for (int c = std::max(0, u - 1); c <= std::min(9, u + 1); ++c) {
        if (before.at<float>(r, c) >= 0.0F) values.push_back(before.at<float>(r, c));
      }
    }
    std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
    return values[values.size() / 2];
  };
  EXPECT_EQ(d.at<float>(4, 4), PostProcessor::kInvalid);
  for (int v = 0; v < 10; ++v) {
    for (int u = 0; u < 10; ++u) {
      if (before.at<float>(v, u) >= 0.0F) {
        EXPECT_EQ(d.at<float>(v, u), reference(u, v)) << u << "," << v;
      }
    }
  }
}

}  // namespace
}  // namespace endoscan::stereo
