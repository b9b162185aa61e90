// ELAS steps 2-3: support points on pairs with known disparity, ambiguity and occlusion.
#include "endoscan/stereo/support_point_filter.hpp"
#include "endoscan/stereo/support_point_matcher.hpp"

#include "stereo_test_data.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

namespace endoscan::stereo {
namespace {

ElasParameters parameters(int disp_max) {
  ElasParameters p = ElasParameters::robotics();
  p.disp_max = disp_max;
  return p;
}

/// Right image = left shifted by an integer disparity: right(x) = left(x + d).
cv::Mat shifted(const cv::Mat& left, int d) {
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, -d, 0, 1, 0);
  cv::Mat right;
  cv::warpAffine(left, right, shift, left.size(), cv::INTER_NEAREST, cv::BORDER_REFLECT);
  return right;
}

TEST(SupportPoints, ConstantDisparityIsFoundExactly) {
  const cv::Mat left = test::random_texture({200, 120}, 1);
  const cv::Mat right = shifted(left, 13);
  DescriptorImage dl, dr;
  dl.compute(left);
  dr.compute(right);
  const SupportPointMatcher matcher(parameters(40));
  cv::Mat grid;
  matcher.match(dl, dr, 1, grid);
  int found = 0, candidates = 0;
  for (int row = 0; row < grid.rows; ++row) {
    for (int col = 0; col < grid.cols; ++col) {
      const int u = col * 5, v = row * 5;
      if (u < 13 + 10 || u > 190 || v < 5 || v > 110) {
        continue;  // the right image's reflected border and the margins
      }
      ++candidates;
      const int d = grid.at<std::int16_t>(row, col);
      if (d >= 0) {
        ++found;
        EXPECT_EQ(d, 13) << "at " << u << "," << v;
      }
    }
  }
  EXPECT_GT(found, candidates * 9 / 10) << found << " of " << candidates;
}

TEST(SupportPoints, PlanarDisparityIsFoundExactlyAtIntegerPoints) {
  // d = 10 + 0.1 u: integer wherever u is a multiple of 10.
  const test::SyntheticPair pair = test::plane_pair({240, 120}, 10.0, 0.1, 0.0, 2);
  DescriptorImage dl, dr;
  dl.compute(pair.left);
  dr.compute(pair.right);
  const SupportPointMatcher matcher(parameters(50));
  std::vector<int> costs;
  int found = 0, tried = 0;
  for (int v = 10; v < 110; v += 5) {
    for (int u = 20; u < 230; u += 10) {
      ++tried;
      const int d = matcher.match_point(dl, dr, u, v, costs);
      if (d >= 0) {
        ++found;
        EXPECT_EQ(d, static_cast<int>(std::lround(pair.truth.at<float>(v, u)))) << u << "," << v;
      }
    }
  }
  EXPECT_GT(found, tried * 8 / 10) << found << " of " << tried;
}

TEST(SupportPoints, UniquenessRejectsAPeriodicPattern) {
  // Vertical stripes with an 8 px period, row-varying brightness and independent sensor noise
  // in each image: every disparity 3 + 8k matches about equally well.
  const int stripes[8] = {128, 170, 188, 170, 128, 86, 68, 86};
  const cv::Mat rows = test::random_texture({1, 100}, 4, 1);
  cv::Mat left(100, 200, CV_8UC1);
  for (int v = 0; v < left.rows; ++v) {
    for (int u = 0; u < left.cols; ++u) {
      left.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(
          stripes[u % 8] + (rows.at<std::uint8_t>(v, 0) - 128) / 4);
    }
  }
  const cv::Mat right = shifted(left, 3);
  DescriptorImage dl, dr;
  dl.compute(left);
  dr.compute(right);
  const SupportPointMatcher matcher(parameters(40));
  std::vector<int> costs;
  int accepted = 0, textured = 0;
  for (int v = 10; v < 90; v += 5) {
    for (int u = 60; u < 190; u += 5) {
      textured += descriptor_texture(dl.at(u, v)) >= 10 ? 1 : 0;
      accepted += matcher.best_disparity(dl, dr, u, v, -1, costs) >= 0 ? 1 : 0;
    }
  }
  EXPECT_GT(textured, 300);
  EXPECT_EQ(accepted, 0) << accepted << " of " << textured << " accepted";
  // With independent sensor noise in each image the tie breaks at random; the ratio test
  // still rejects most, and the left-right check most of the rest.
  cv::Mat noise(left.size(), CV_16SC1);
  cv::RNG rng(7);
  cv::Mat noisy_left, noisy_right;
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
  cv::add(left, noise, noisy_left, cv::noArray(), CV_8U);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
  cv::add(right, noise, noisy_right, cv::noArray(), CV_8U);
  dl.compute(noisy_left);
  dr.compute(noisy_right);
  int one_sided = 0, checked = 0;
  for (int v = 10; v < 90; v += 5) {
    for (int u = 60; u < 190; u += 5) {
      one_sided += matcher.best_disparity(dl, dr, u, v, -1, costs) >= 0 ? 1 : 0;
      checked += matcher.match_point(dl, dr, u, v, costs) >= 0 ? 1 : 0;
    }
  }
  std::printf("noisy stripes: %d of %d pass the ratio test, %d also the LR check\n", one_sided,
              textured, checked);
  EXPECT_LT(one_sided, textured / 4);
  EXPECT_LT(checked, textured / 10);
  // The same texture without the period (a random texture with the same noise) passes.
  const cv::Mat random_left = test::random_texture({200, 100}, 8);
  DescriptorImage dlr, drr;
  dlr.compute(random_left);
  drr.compute(shifted(random_left, 3));
  int random_accepted = 0;
  for (int v = 10; v < 90; v += 5) {
    for (int u = 60; u < 190; u += 5) {
      random_accepted += matcher.best_disparity(dlr, drr, u, v, -1, costs) == 3 ? 1 : 0;
    }
  }
  EXPECT_GT(random_accepted, textured * 9 / 10);
}

/// A foreground square (disparity 20) over a background (disparity 4): left pixels
/// u in [84, 100) of the square's rows see background that the square hides from the right.
struct OcclusionPair {
  cv::Mat left, right;
};
OcclusionPair occlusion_pair() {
  const cv::Mat background = test::random_texture({240, 160}, 5);
  const cv::Mat foreground = test::random_texture({240, 160}, 6);
  OcclusionPair pair{cv::Mat(160, 240, CV_8UC1), cv::Mat(160, 240, CV_8UC1)};
  for (int v = 0; v < 160; ++v) {
    for (int x = 0; x < 240; ++x) {
      const bool square_row = v >= 40 && v < 120;
      pair.right.at<std::uint8_t>(v, x) = square_row && x >= 80 && x < 140
                                              ? foreground.at<std::uint8_t>(v, x)
                                              : background.at<std::uint8_t>(v, x);
      const bool in_square = square_row && x - 20 >= 80 && x - 20 < 140;
      pair.left.at<std::uint8_t>(v, x) = in_square ? foreground.at<std::uint8_t>(v, x - 20)
                                                   : background.at<std::uint8_t>(v, std::max(0, x - 4));
    }
  }
  return pair;
}

TEST(SupportPoints, LeftRightCheckRejectsOccludedPoints) {
  const OcclusionPair pair = occlusion_pair();
  DescriptorImage dl, dr;
  dl.compute(pair.left);
  dr.compute(pair.right);
  const SupportPointMatcher matcher(parameters(40));
  std::vector<int> costs;
  int occluded_tried = 0, occluded_one_sided = 0, occluded_checked = 0;
  int visible = 0, visible_found = 0;
  for (int v = 45; v < 115; ++v) {
    for (int u = 87; u < 97; ++u) {  // inside the occluded strip, 2 px clear of its edges
      ++occluded_tried;
      occluded_one_sided += matcher.best_disparity(dl, dr, u, v, -1, costs) >= 0 ? 1 : 0;
      occluded_checked += matcher.match_point(dl, dr, u, v, costs) >= 0 ? 1 : 0;
    }
    for (int u : {40, 60, 110, 130, 150, 180, 200}) {  // background or square, clear of edges
      ++visible;
      const int d = matcher.match_point(dl, dr, u, v, costs);
      const int expected = (u >= 100 && u < 160) ? 20 : 4;
      if (d >= 0) {
        ++visible_found;
        EXPECT_EQ(d, expected) << u << "," << v;
      }
    }
  }
  std::printf("occluded strip: %d tried, %d pass one-sided, %d pass the LR check\n",
              occluded_tried, occluded_one_sided, occluded_checked);
  EXPECT_GT(occluded_one_sided, occluded_tried / 10);  // the check has work to do
  EXPECT_LE(occluded_checked, occluded_tried / 100);
  EXPECT_GT(visible_found, visible * 9 / 10);
}

TEST(SupportPointFilter, DropsIsolatedOutliersAndRedundantPoints) {
  ElasParameters p = ElasParameters::robotics();
  cv::Mat grid(20, 20, CV_16SC1, cv::Scalar(30));
  grid.at<std::int16_t>(10, 10) = 90;  // an outlier among agreeing neighbours
  grid.at<std::int16_t>(3, 17) = -1;
  SupportPointFilter filter(p);
  filter.remove_inconsistent(grid, 2);
  EXPECT_EQ(grid.at<std::int16_t>(10, 10), -1);
  EXPECT_EQ(grid.at<std::int16_t>(10, 11), 30);
  filter.remove_redundant(grid);
  // A constant field keeps its border (no neighbour on one side) and a sparse interior.
  EXPECT_EQ(grid.at<std::int16_t>(0, 0), 30);
  EXPECT_EQ(grid.at<std::int16_t>(0, 5), -1);
  const int kept = cv::countNonZero(grid >= 0);
  EXPECT_LT(kept, 400 / 3);
  EXPECT_GT(kept, 20);
}

TEST(SupportPointFilter, CornersTakeTheNearestDisparity) {
  std::vector<SupportPoint> points{{10, 10, 7}, {90, 70, 33}};
  SupportPointFilter::add_corners({100, 80}, points);
  ASSERT_EQ(points.size(), 6U);
  EXPECT_EQ(points[2].d, 7);   // (0, 0)
  EXPECT_EQ(points[5].d, 33);  // (99, 79)
  EXPECT_EQ(points[5].u, 99);
}

}  // namespace
}  // namespace endoscan::stereo
