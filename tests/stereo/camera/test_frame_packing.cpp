// Packed frames split into exactly the views they were packed from, and pairs are checked
// against the calibrated size.
#include "endoscan/stereo/frame_checks.hpp"
#include "endoscan/stereo/frame_packing.hpp"

#include <gtest/gtest.h>

namespace endoscan::stereo {
namespace {

using core::Status;

cv::Mat random_view(int seed) {
  cv::Mat view(48, 64, CV_8UC3);
  cv::theRNG().state = static_cast<std::uint64_t>(seed);
  cv::randu(view, cv::Scalar::all(0), cv::Scalar::all(256));
  return view;
}

bool equal(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

TEST(FramePacking, SideBySideTakesTheLeftAndRightHalves) {
  const cv::Mat left = random_view(1);
  const cv::Mat right = random_view(2);
  cv::Mat packed;
  ASSERT_TRUE(pack_frame(left, right, FramePacking::kSideBySide, &packed).is_ok());
  ASSERT_EQ(packed.size(), cv::Size(128, 48));
  EXPECT_TRUE(equal(packed.colRange(64, 128), right));
  cv::Mat out_left, out_right;
  ASSERT_TRUE(split_frame(packed, FramePacking::kSideBySide, &out_left, &out_right).is_ok());
  EXPECT_TRUE(equal(out_left, left));
  EXPECT_TRUE(equal(out_right, right));
}

TEST(FramePacking, LineInterlacedTakesEvenRowsLeftAndOddRowsRight) {
  const cv::Mat left = random_view(3);
  const cv::Mat right = random_view(4);
  cv::Mat packed;
  ASSERT_TRUE(pack_frame(left, right, FramePacking::kLineInterlaced, &packed).is_ok());
  ASSERT_EQ(packed.size(), cv::Size(64, 96));
  EXPECT_TRUE(equal(packed.row(10), left.row(5)));
  EXPECT_TRUE(equal(packed.row(11), right.row(5)));
  cv::Mat out_left, out_right;
  ASSERT_TRUE(split_frame(packed, FramePacking::kLineInterlaced, &out_left, &out_right).is_ok());
  EXPECT_TRUE(equal(out_left, left));
  EXPECT_TRUE(equal(out_right, right));
}

TEST(FramePacking, OddSizesAndEmptyFramesAreErrorsNamingTheSize) {
  cv::Mat left, right;
  const Status odd_width = split_frame(cv::Mat(48, 65, CV_8UC3, cv::Scalar::all(0)),
                                       FramePacking::kSideBySide, &left, &right);
  ASSERT_FALSE(odd_width.is_ok());
  EXPECT_NE(odd_width.message().find("65x48"), std::string::npos) << odd_width.message();
  const Status odd_height = split_frame(cv::Mat(47, 64, CV_8UC3, cv::Scalar::all(0)),
                                        FramePacking::kLineInterlaced, &left, &right);
  ASSERT_FALSE(odd_height.is_ok());
  EXPECT_NE(odd_height.message().find("64x47"), std::string::npos) << odd_height.message();
  EXPECT_FALSE(split_frame(cv::Mat(), FramePacking::kSideBySide, &left, &right).is_ok());
}

TEST(FrameChecks, SizeMismatchNamesBothSizes) {
  StereoPair pair;
  pair.left = cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0));
  pair.right = pair.left.clone();
  EXPECT_TRUE(check_pair(pair, {640, 480}, {640, 480}).is_ok());
  EXPECT_TRUE(check_pair(pair, {}, {}).is_ok());
  const Status status = check_pair(pair, {720, 576}, {720, 576});
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("640x480"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("720x576"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("left"), std::string::npos) << status.message();
}

TEST(FrameChecks, GreyFramesBecomeBgr8AndFloatFramesAreRejected) {
  cv::Mat grey(4, 4, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(ensure_bgr8(&grey).is_ok());
  ASSERT_EQ(grey.type(), CV_8UC3);
  EXPECT_EQ(grey.at<cv::Vec3b>(2, 2), cv::Vec3b(77, 77, 77));
  cv::Mat depth(4, 4, CV_32FC1, cv::Scalar(1.0));
  EXPECT_FALSE(ensure_bgr8(&depth).is_ok());
}

}  // namespace
}  // namespace endoscan::stereo
