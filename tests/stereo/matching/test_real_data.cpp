// Accuracy on real and rendered data: Middlebury Aloe (ELAS vs SGBM) and the simulator's
// laparoscope pair against its depth truth.
#include "endoscan/stereo/disparity_matcher.hpp"
#include "endoscan/stereo/elas.hpp"

#include "stereo_test_data.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

namespace endoscan::stereo {
namespace {

test::ErrorStats run_on_aloe(const MatcherOptions& options, const test::AloePair& aloe) {
  std::unique_ptr<DisparityMatcher> m;
  EXPECT_TRUE(make_matcher(options, &m).is_ok());
  cv::Mat disparity;
  EXPECT_TRUE(m->compute(aloe.left, aloe.right, disparity).is_ok());
  const cv::Mat all(aloe.truth.size(), CV_8UC1, cv::Scalar(255));
  const test::ErrorStats s = test::error_stats(disparity, aloe.truth, all, 3.0);
  std::printf("Aloe %s %s: density %.2f%%, bad(>3px) %.2f%% of valid, %.2f%% counting invalid\n",
              m->name().c_str(), options.method == MatcherMethod::kElas ? options.preset.c_str() : "block 5",
              100.0 * s.density, 100.0 * s.bad_rate, 100.0 * s.bad_all_rate);
  return s;
}

TEST(RealData, AloeElasMiddleburyVersusSgbm) {
  const test::AloePair aloe = test::load_aloe();
  ASSERT_EQ(aloe.left.size(), cv::Size(1282, 1110));
  MatcherOptions options;
  options.preset = "middlebury";
  options.disp_max = 255;
  options.threads = 2;
  const test::ErrorStats elas = run_on_aloe(options, aloe);
  options.preset = "robotics";
  const test::ErrorStats robotics = run_on_aloe(options, aloe);
  options.method = MatcherMethod::kSgbm;
  const test::ErrorStats sgbm = run_on_aloe(options, aloe);
  // Regression guards a little behind what this implementation measured (middlebury 94.2%
  // dense, 4.7% bad, 10.2% bad counting invalid; robotics 82.7% / 1.6%; SGBM 69.5% / 2.6%):
  // density at most 3 points lower, bad rates at most about 1.3 points higher.
  EXPECT_GT(elas.density, 0.912);
  EXPECT_LT(elas.bad_rate, 0.060);
  EXPECT_LT(elas.bad_all_rate, 0.115);
  EXPECT_GT(robotics.density, 0.797);
  EXPECT_LT(robotics.bad_rate, 0.029);
  EXPECT_GT(sgbm.density, 0.66);
  EXPECT_LT(sgbm.bad_rate, 0.039);
  // What ELAS is for: much denser than SGBM at a comparable error rate.
  EXPECT_GT(elas.density, sgbm.density + 0.15);
  EXPECT_LT(elas.bad_all_rate, sgbm.bad_all_rate);
}

TEST(RealData, SimulatedLaparoscopeMatchesDepthTruth) {
  const test::SimPair pair = test::render_sim_pair();
  MatcherOptions options;
  options.disp_max = 127;
  std::unique_ptr<DisparityMatcher> m;
  ASSERT_TRUE(make_matcher(options, &m).is_ok());
  cv::Mat disparity;
  ASSERT_TRUE(m->compute(pair.left, pair.right, disparity).is_ok());
  // The tissue, clear of the image borders (no right match there).
  cv::Mat mask = cv::Mat::zeros(pair.truth.size(), CV_8UC1);
  mask(cv::Rect(100, 10, pair.truth.cols - 110, pair.truth.rows - 20)).setTo(255);
  const test::ErrorStats s = test::error_stats(disparity, pair.truth, mask, 1.0);
  std::printf("sim tissue: density %.2f%%, median |e| %.3f px, bad(>1px) %.2f%%\n",
              100.0 * s.density, s.median_abs_px, 100.0 * s.bad_rate);
  EXPECT_GT(s.density, 0.90);
  EXPECT_LT(s.median_abs_px, 0.5);
  EXPECT_LT(s.bad_rate, 0.02);  // measured 0.2%
}

}  // namespace
}  // namespace endoscan::stereo
