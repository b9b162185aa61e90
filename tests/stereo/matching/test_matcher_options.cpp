// make_matcher() and compute() reject bad options and bad input with a message, never throw.
#include "endoscan/stereo/disparity_matcher.hpp"
#include "endoscan/stereo/elas.hpp"
#include "endoscan/stereo/sgbm_matcher.hpp"

#include "stereo_test_data.hpp"

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>

#include <memory>
#include <string>

namespace endoscan::stereo {
namespace {

void expect_error(const core::Status& status, const std::string& fragment) {
  EXPECT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find(fragment), std::string::npos)
      << "message \"" << status.message() << "\" should mention \"" << fragment << "\"";
}

std::unique_ptr<DisparityMatcher> matcher(MatcherMethod method, int disp_max = 63) {
  MatcherOptions options;
  options.method = method;
  options.disp_max = disp_max;
  std::unique_ptr<DisparityMatcher> out;
  EXPECT_TRUE(make_matcher(options, &out).is_ok());
  return out;
}

TEST(MakeMatcher, BuildsBothMethods) {
  EXPECT_EQ(matcher(MatcherMethod::kElas)->name(), "elas");
  EXPECT_EQ(matcher(MatcherMethod::kSgbm)->name(), "sgbm");
}

TEST(MakeMatcher, RejectsBadOptionsNamingTheField) {
  std::unique_ptr<DisparityMatcher> out;
  MatcherOptions options;
  options.preset = "kitti";
  expect_error(make_matcher(options, &out), "preset");
  options = MatcherOptions{};
  options.disp_min = 50;
  options.disp_max = 40;
  expect_error(make_matcher(options, &out), "disp_max");
  options = MatcherOptions{};
  options.disp_min = -1;
  expect_error(make_matcher(options, &out), "disp_min");
  options = MatcherOptions{};
  options.threads = 0;
  expect_error(make_matcher(options, &out), "threads");
  options = MatcherOptions{};
  options.method = MatcherMethod::kSgbm;
  options.sgbm_block_size = 4;
  expect_error(make_matcher(options, &out), "sgbm_block_size");
  EXPECT_EQ(out, nullptr);
  expect_error(make_matcher(MatcherOptions{}, nullptr), "null");
}

TEST(ElasParameters, ValidateNamesTheField) {
  ElasParameters p;
  p.grid_size = 0;
  expect_error(p.validate(), "grid_size");
  p = ElasParameters::middlebury();
  p.support_threshold = 1.5F;
  expect_error(p.validate(), "support_threshold");
  EXPECT_TRUE(ElasParameters::robotics().validate().is_ok());
  EXPECT_TRUE(ElasParameters::middlebury().validate().is_ok());
}

TEST(DisparityMatcher, RejectsBadInputWithAMessage) {
  const cv::Mat image = test::random_texture({120, 80}, 21);
  for (MatcherMethod method : {MatcherMethod::kElas, MatcherMethod::kSgbm}) {
    auto m = matcher(method);
    cv::Mat out(3, 3, CV_32FC1, cv::Scalar(7.0F));
    expect_error(m->compute(cv::Mat(), image, out), "empty");
    expect_error(m->compute(image, cv::Mat(), out), "empty");
    expect_error(m->compute(image, image(cv::Rect(0, 0, 100, 80)), out), "size mismatch");
    cv::Mat as_float;
    image.convertTo(as_float, CV_32F);
    expect_error(m->compute(as_float, as_float, out), "CV_8UC1");
    cv::Mat bgr;
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
    expect_error(m->compute(image, bgr, out), "type");
    EXPECT_EQ(out.cols, 3) << "output untouched on error";
    auto wide = matcher(method, 120);  // disp_max == width
    expect_error(wide->compute(image, image, out), "width");
    EXPECT_TRUE(m->compute(image, image, out).is_ok());
    EXPECT_EQ(out.size(), image.size());
    EXPECT_EQ(out.type(), CV_32FC1);
  }
}

TEST(SgbmMatcher, RestoresOpenCvsThreadCount) {
  const test::SyntheticPair pair = test::plane_pair({200, 120}, 10.0, 0.0, 0.0, 22);
  MatcherOptions options;
  options.method = MatcherMethod::kSgbm;
  options.disp_max = 40;
  options.threads = 1;
  std::unique_ptr<DisparityMatcher> m;
  ASSERT_TRUE(make_matcher(options, &m).is_ok());
  const int before = cv::getNumThreads();
  cv::Mat out;
  ASSERT_TRUE(m->compute(pair.left, pair.right, out).is_ok());
  EXPECT_EQ(cv::getNumThreads(), before);
  // A constant disparity of 10 is found (float px, not fixed point).
  EXPECT_NEAR(out.at<float>(60, 100), 10.0F, 0.5F);
}

TEST(SgbmMatcher, DispMinShiftsTheRange) {
  const test::SyntheticPair pair = test::plane_pair({200, 120}, 30.0, 0.0, 0.0, 23);
  MatcherOptions options;
  options.method = MatcherMethod::kSgbm;
  options.disp_min = 20;
  options.disp_max = 40;  // 21 disparities -> 32 searched, above 40 reported invalid
  std::unique_ptr<DisparityMatcher> m;
  ASSERT_TRUE(make_matcher(options, &m).is_ok());
  cv::Mat out;
  ASSERT_TRUE(m->compute(pair.left, pair.right, out).is_ok());
  EXPECT_NEAR(out.at<float>(60, 120), 30.0F, 0.5F);
  double max_d = 0.0;
  cv::minMaxLoc(out, nullptr, &max_d);
  EXPECT_LE(max_d, 40.0);
}

}  // namespace
}  // namespace endoscan::stereo
