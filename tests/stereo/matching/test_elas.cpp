// ELAS end to end on synthetic pairs with exact truth; thread invariance; the pieces between.
#include "endoscan/stereo/elas.hpp"

#include "stereo_test_data.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace endoscan::stereo {
namespace {

/// Pixels whose truth is matchable: margins off, and the right match inside the image.
cv::Mat matchable_mask(const cv::Mat& truth, int margin) {
  cv::Mat mask = cv::Mat::zeros(truth.size(), CV_8UC1);
  for (int v = margin; v < truth.rows - margin; ++v) {
    for (int u = margin; u < truth.cols - margin; ++u) {
      mask.at<std::uint8_t>(v, u) =
          static_cast<float>(u) - truth.at<float>(v, u) >= static_cast<float>(margin) ? 255 : 0;
    }
  }
  return mask;
}

TEST(Elas, SlantedPlaneIsDenseAndAccurate) {
  const test::SyntheticPair pair = test::plane_pair({400, 300}, 12.0, 0.08, 0.03, 11);
  ElasParameters p = ElasParameters::robotics();
  p.disp_max = 63;
  Elas elas(p);
  cv::Mat left, right;
  ASSERT_TRUE(elas.compute_both(pair.left, pair.right, left, right).is_ok());
  ASSERT_EQ(left.type(), CV_32FC1);
  ASSERT_EQ(left.size(), pair.left.size());
  const test::ErrorStats stats = test::error_stats(left, pair.truth, matchable_mask(pair.truth, 10), 1.0);
  std::printf("slanted plane: density %.4f, median |e| %.3f px, bad(>1px) %.4f, %zu support points\n",
              stats.density, stats.median_abs_px, stats.bad_rate, elas.support_points().size());
  EXPECT_GT(stats.density, 0.95);
  EXPECT_LT(stats.median_abs_px, 0.5);
  EXPECT_LT(stats.bad_rate, 0.03);
  // The right map: right pixel x sees left pixel x + d.
  cv::Mat right_truth(pair.truth.size(), CV_32FC1);
  for (int v = 0; v < right_truth.rows; ++v) {
    for (int x = 0; x < right_truth.cols; ++x) {
      right_truth.at<float>(v, x) =
          static_cast<float>((12.0 + 0.08 * x + 0.03 * v) / (1.0 - 0.08));
    }
  }
  cv::Mat right_mask = cv::Mat::zeros(right.size(), CV_8UC1);
  right_mask(cv::Rect(10, 10, right.cols - 60, right.rows - 20)).setTo(255);
  const test::ErrorStats right_stats = test::error_stats(right, right_truth, right_mask, 1.0);
  EXPECT_GT(right_stats.density, 0.9);
  EXPECT_LT(right_stats.median_abs_px, 0.5);
}

TEST(Elas, MiddleburyPresetIsDenseOnThePlane) {
  const test::SyntheticPair pair = test::plane_pair({320, 240}, 8.0, -0.02, 0.05, 12);
  ElasParameters p = ElasParameters::middlebury();
  p.disp_max = 63;
  Elas elas(p);
  cv::Mat left;
  ASSERT_TRUE(elas.compute(pair.left, pair.right, left).is_ok());
  const test::ErrorStats stats = test::error_stats(left, pair.truth, matchable_mask(pair.truth, 10), 1.0);
  EXPECT_GT(stats.density, 0.98);
  EXPECT_LT(stats.median_abs_px, 0.5);
  EXPECT_LT(stats.bad_rate, 0.03);
}

TEST(Elas, TwoThreadsGiveBitIdenticalMaps) {
  // Every stage either splits by rows with per-row results or runs serially, so the maps
  // must match exactly.
  const test::SyntheticPair pair = test::plane_pair({360, 250}, 20.0, 0.05, -0.04, 13);
  for (const ElasParameters& preset : {ElasParameters::robotics(), ElasParameters::middlebury()}) {
    ElasParameters p = preset;
    p.disp_max = 80;
    Elas one(p, 1), two(p, 2);
    cv::Mat l1, r1, l2, r2;
    ASSERT_TRUE(one.compute_both(pair.left, pair.right, l1, r1).is_ok());
    ASSERT_TRUE(two.compute_both(pair.left, pair.right, l2, r2).is_ok());
    EXPECT_EQ(cv::countNonZero(l1 != l2), 0);
    EXPECT_EQ(cv::countNonZero(r1 != r2), 0);
    EXPECT_GT(cv::countNonZero(l1 > 0), l1.total() / 2);
  }
}

TEST(Elas, RepeatedCallsReuseBuffersAndAgree) {
  const test::SyntheticPair a = test::plane_pair({300, 200}, 10.0, 0.0, 0.0, 14);
  const test::SyntheticPair b = test::plane_pair({200, 150}, 5.0, 0.0, 0.0, 15);
  ElasParameters p = ElasParameters::robotics();
  p.disp_max = 63;
  Elas elas(p);
  cv::Mat first, other, again;
  ASSERT_TRUE(elas.compute(a.left, a.right, first).is_ok());
  ASSERT_TRUE(elas.compute(b.left, b.right, other).is_ok());  // different size in between
  ASSERT_TRUE(elas.compute(a.left, a.right, again).is_ok());
  EXPECT_EQ(cv::countNonZero(first != again), 0);
}

TEST(Elas, BgrInputMatchesGreyInput) {
  const test::SyntheticPair pair = test::plane_pair({200, 150}, 9.0, 0.0, 0.0, 16);
  cv::Mat left_bgr, right_bgr;
  cv::cvtColor(pair.left, left_bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(pair.right, right_bgr, cv::COLOR_GRAY2BGR);
  ElasParameters p = ElasParameters::robotics();
  p.disp_max = 40;
  Elas elas(p);
  cv::Mat grey_result, bgr_result;
  ASSERT_TRUE(elas.compute(pair.left, pair.right, grey_result).is_ok());
  ASSERT_TRUE(elas.compute(left_bgr, right_bgr, bgr_result).is_ok());
  EXPECT_EQ(cv::countNonZero(grey_result != bgr_result), 0);
}

}  // namespace
}  // namespace endoscan::stereo
