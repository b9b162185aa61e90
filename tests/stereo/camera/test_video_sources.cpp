// Recorded sessions and packed captures deliver pairs in order, split correctly, and end
// (or loop) as configured.
#include "video_fixtures.hpp"

#include "endoscan/stereo/frame_packing.hpp"
#include "endoscan/stereo/stereo_source.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

namespace endoscan::stereo {
namespace {

using core::Status;
using test::decode_id;
using test::id_frames;

constexpr int kFrames = 10;
constexpr int kRightOffset = 100;  // right frame i carries id 100 + i

class VideoSources : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::make_temp_dir("video");
    left_ = dir_ + "/left.avi";
    right_ = dir_ + "/right.avi";
    ASSERT_TRUE(test::write_video(left_, id_frames(0, kFrames)));
    ASSERT_TRUE(test::write_video(right_, id_frames(kRightOffset, kFrames)));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  StereoSourceOptions files(bool loop) const {
    StereoSourceOptions options;
    options.kind = SourceKind::kVideoFiles;
    options.left = left_;
    options.right = right_;
    options.loop = loop;
    return options;
  }
  // Writes one packed video from the id frames of both sides.
  std::string packed_video(FramePacking packing) const {
    const auto left = id_frames(0, kFrames);
    const auto right = id_frames(kRightOffset, kFrames);
    std::vector<cv::Mat> packed(kFrames);
    for (int i = 0; i < kFrames; ++i) {
      EXPECT_TRUE(pack_frame(left[i], right[i], packing, &packed[i]).is_ok());
    }
    std::string path = dir_ + "/packed.avi";
    EXPECT_TRUE(test::write_video(path, packed));
    return path;
  }

  std::string dir_, left_, right_;
};

TEST_F(VideoSources, TwoFilesGivePairsInOrderWithMatchingIndices) {
  std::int64_t clock_ns = 1000;
  StereoSourceOptions options = files(false);
  options.now_ns = [&clock_ns] { return clock_ns += 10; };
  auto source = make_stereo_source(options);
  ASSERT_TRUE(source->open().is_ok());
  for (int i = 0; i < kFrames; ++i) {
    StereoPair pair;
    const Status status = source->grab(&pair);
    ASSERT_TRUE(status.is_ok()) << i << ": " << status.message();
    EXPECT_EQ(decode_id(pair.left), i);
    EXPECT_EQ(decode_id(pair.right), kRightOffset + i);
    EXPECT_EQ(pair.index, static_cast<std::uint64_t>(i));
    EXPECT_EQ(pair.left.size(), cv::Size(test::kWidthPx, test::kHeightPx));
    EXPECT_EQ(pair.left.type(), CV_8UC3);
    EXPECT_EQ(pair.stamp_ns, 1010 + 10 * i) << "one clock reading per pair";
  }
}

TEST_F(VideoSources, EndOfFileWithoutLoopIsAnErrorAndFinishes) {
  auto source = make_stereo_source(files(false));
  ASSERT_TRUE(source->open().is_ok());
  StereoPair pair;
  for (int i = 0; i < kFrames; ++i) ASSERT_TRUE(source->grab(&pair).is_ok()) << i;
  const Status end = source->grab(&pair);
  ASSERT_FALSE(end.is_ok());
  EXPECT_NE(end.message().find("end of"), std::string::npos) << end.message();
  EXPECT_TRUE(source->finished());
  EXPECT_FALSE(source->is_open());
  EXPECT_FALSE(source->grab(&pair).is_ok());
}

TEST_F(VideoSources, EndOfFileWithLoopWrapsToTheFirstPair) {
  auto source = make_stereo_source(files(true));
  ASSERT_TRUE(source->open().is_ok());
  std::vector<int> left_ids;
  for (int i = 0; i < 2 * kFrames + 3; ++i) {
    StereoPair pair;
    ASSERT_TRUE(source->grab(&pair).is_ok()) << i;
    left_ids.push_back(decode_id(pair.left));
    EXPECT_EQ(decode_id(pair.right), kRightOffset + left_ids.back()) << i;
  }
  for (int i = 0; i < 2 * kFrames + 3; ++i) EXPECT_EQ(left_ids[i], i % kFrames) << i;
  EXPECT_FALSE(source->finished());
}

TEST_F(VideoSources, ShorterFileEndsThePairStream) {
  ASSERT_TRUE(test::write_video(right_, id_frames(kRightOffset, 4)));
  auto source = make_stereo_source(files(false));
  ASSERT_TRUE(source->open().is_ok());
  StereoPair pair;
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(source->grab(&pair).is_ok()) << i;
  EXPECT_FALSE(source->grab(&pair).is_ok());
  EXPECT_TRUE(source->finished());
}

TEST_F(VideoSources, MissingFileIsAnErrorNamingIt) {
  StereoSourceOptions options = files(false);
  options.right = dir_ + "/no_such_right.avi";
  auto source = make_stereo_source(options);
  const Status status = source->open();
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("no_such_right.avi"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("right"), std::string::npos) << status.message();
  EXPECT_FALSE(source->is_open());
}

TEST_F(VideoSources, SideBySideSplitsIntoLeftAndRightHalves) {
  StereoSourceOptions options;
  options.kind = SourceKind::kSideBySide;
  options.left = packed_video(FramePacking::kSideBySide);
  auto source = make_stereo_source(options);
  ASSERT_TRUE(source->open().is_ok());
  for (int i = 0; i < kFrames; ++i) {
    StereoPair pair;
    ASSERT_TRUE(source->grab(&pair).is_ok()) << i;
    EXPECT_EQ(pair.left.size(), cv::Size(test::kWidthPx, test::kHeightPx));
    EXPECT_EQ(pair.right.size(), cv::Size(test::kWidthPx, test::kHeightPx));
    EXPECT_EQ(decode_id(pair.left), i);
    EXPECT_EQ(decode_id(pair.right), kRightOffset + i);
  }
  StereoPair pair;
  EXPECT_FALSE(source->grab(&pair).is_ok());
  EXPECT_TRUE(source->finished());
}

TEST_F(VideoSources, LineInterlacedSplitsEvenRowsLeftAndOddRowsRight) {
  StereoSourceOptions options;
  options.kind = SourceKind::kLineInterlaced;
  options.left = packed_video(FramePacking::kLineInterlaced);
  options.loop = true;
  auto source = make_stereo_source(options);
  ASSERT_TRUE(source->open().is_ok());
  for (int i = 0; i < kFrames + 2; ++i) {
    StereoPair pair;
    ASSERT_TRUE(source->grab(&pair).is_ok()) << i;
    EXPECT_EQ(pair.left.size(), cv::Size(test::kWidthPx, test::kHeightPx));
    EXPECT_EQ(decode_id(pair.left), i % kFrames);
    EXPECT_EQ(decode_id(pair.right), kRightOffset + i % kFrames);
  }
}

// A recorded session of real images: OpenCV's chessboard pairs come back in order and
// close to the originals (MJPEG is lossy, so compared by PSNR).
TEST_F(VideoSources, RecordedChessboardSessionComesBackInOrder) {
  const std::string data = "/usr/share/doc/opencv-doc/examples/data/";
  std::vector<cv::Mat> lefts, rights;
  for (const char* n : {"01", "02", "03", "04", "05"}) {
    lefts.push_back(cv::imread(data + "left" + n + ".jpg", cv::IMREAD_COLOR));
    rights.push_back(cv::imread(data + "right" + n + ".jpg", cv::IMREAD_COLOR));
    ASSERT_FALSE(lefts.back().empty() || rights.back().empty()) << "missing " << data;
  }
  ASSERT_TRUE(test::write_video(left_, lefts));
  ASSERT_TRUE(test::write_video(right_, rights));
  auto source = make_stereo_source(files(false));
  ASSERT_TRUE(source->open().is_ok());
  for (std::size_t i = 0; i < lefts.size(); ++i) {
    StereoPair pair;
    ASSERT_TRUE(source->grab(&pair).is_ok()) << i;
    ASSERT_EQ(pair.left.size(), cv::Size(640, 480));
    EXPECT_GT(cv::PSNR(pair.left, lefts[i]), 30.0) << i;
    EXPECT_GT(cv::PSNR(pair.right, rights[i]), 30.0) << i;
    // The neighbour is a different view: the match above is not a coincidence.
    EXPECT_LT(cv::PSNR(pair.left, lefts[(i + 1) % lefts.size()]), 25.0) << i;
  }
}

}  // namespace
}  // namespace endoscan::stereo
