// `endoscan mosaic` end to end: known-truth pCLE frames (the real tissue-paper texture along
// the spiral, the simulator's honeycomb, noise) written as a directory of PNGs or an MJPG
// video, mosaicked by the real executable; the track is checked against the path.
#include "child_process.hpp"

#include <endoscan/sim/fibre_bundle.hpp>
#include <pcle_sequence.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using endoscan::test::ChildProcess;

struct TrackRow {
  long frame = -1;
  double x_px = 0.0;
  double y_px = 0.0;
  double ncc = 0.0;
  int valid = -1;
};

/// The track's rows; `header` gets the first line.
std::vector<TrackRow> read_track(const std::string& path, std::string* header) {
  std::ifstream in(path);
  std::vector<TrackRow> rows;
  if (!std::getline(in, *header)) return rows;
  std::string line;
  while (std::getline(in, line)) {
    TrackRow row;
    char c1 = 0, c2 = 0, c3 = 0, c4 = 0;
    std::istringstream fields(line);
    fields >> row.frame >> c1 >> row.x_px >> c2 >> row.y_px >> c3 >> row.ncc >> c4 >> row.valid;
    if (!fields || c1 != ',' || c2 != ',' || c3 != ',' || c4 != ',') row.valid = -1;
    rows.push_back(row);
  }
  return rows;
}

/// Errors of the valid rows against the path (positions relative to the first frame).
struct TrackCheck {
  int valid = 0;
  double max_error_px = 0.0;
  long worst_frame = -1;
};

TrackCheck check_track(const std::vector<TrackRow>& rows, const endoscan::test::FramePath& path) {
  TrackCheck check;
  for (const TrackRow& row : rows) {
    if (row.valid != 1) continue;
    ++check.valid;
    const cv::Point2d truth = path[static_cast<std::size_t>(row.frame)] - path.front();
    const double error = std::hypot(row.x_px - truth.x, row.y_px - truth.y);
    if (error > check.max_error_px) {
      check.max_error_px = error;
      check.worst_frame = row.frame;
    }
  }
  return check;
}

class MosaicCli : public ::testing::Test {
 protected:
  static constexpr int kFrames = 200;

  static void SetUpTestSuite() {
    const cv::Mat texture = endoscan::test::load_tissue_texture(ENDOSCAN_SHARED_DIR);
    if (texture.empty()) return;
    const endoscan::sim::FibreBundle bundle{endoscan::sim::FibreBundleConfig{}};
    maker_ = std::make_unique<endoscan::test::PcleFrameMaker>(texture, bundle.response());
    path_ = endoscan::test::spiral_path();
    path_.resize(kFrames);
  }
  static void TearDownTestSuite() { maker_.reset(); }

  void SetUp() override {
    if (!maker_) GTEST_SKIP() << "shared/data/fibre-bundle images not found";
    dir_ = "/tmp/endoscan_mosaic_cli_" + std::to_string(getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ + "/frames");
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  static cv::Mat frame(int index) { return maker_->frame(path_[static_cast<std::size_t>(index)], index); }
  static std::string frame_name(int index) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%04d.png", index);
    return name;
  }
  void write_frames() const {
    for (int i = 0; i < kFrames; ++i) ASSERT_TRUE(cv::imwrite(path("frames/" + frame_name(i)), frame(i)));
  }
  /// Runs `endoscan mosaic` with these arguments; the exit code, the output in `output_`.
  int mosaic(std::vector<std::string> args) {
    args.insert(args.begin(), {ENDOSCAN_EXE, "mosaic"});
    ChildProcess run(args);
    const int code = run.wait(60.0);
    output_ = run.output();
    return code;
  }
  int mosaic_default(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"--input", path("frames"), "--out", path("mosaic.png"), "--track", path("track.csv")};
    args.insert(args.end(), extra.begin(), extra.end());
    return mosaic(args);
  }
  std::vector<TrackRow> track() const {
    std::string header;
    std::vector<TrackRow> rows = read_track(path("track.csv"), &header);
    EXPECT_EQ(header, "frame,x_px,y_px,ncc,valid");
    EXPECT_EQ(rows.size(), static_cast<std::size_t>(kFrames));
    for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].frame, static_cast<long>(i));
    return rows;
  }

  static std::unique_ptr<endoscan::test::PcleFrameMaker> maker_;
  static endoscan::test::FramePath path_;
  std::string dir_;
  std::string output_;
};
std::unique_ptr<endoscan::test::PcleFrameMaker> MosaicCli::maker_;
endoscan::test::FramePath MosaicCli::path_;

TEST_F(MosaicCli, DirectoryOfFramesGivesAnAccurateTrackAndTheMosaic) {
  write_frames();
  ASSERT_EQ(mosaic_default(), 0) << output_;
  const std::vector<TrackRow> rows = track();
  const TrackCheck check = check_track(rows, path_);
  std::printf("[mosaic cli] directory: %d/%d valid, max error %.3f px (frame %ld)\n", check.valid, kFrames,
              check.max_error_px, check.worst_frame);
  EXPECT_GE(check.valid, kFrames * 98 / 100);
  EXPECT_LE(check.max_error_px, 1.5) << "frame " << check.worst_frame;
  // The seen part of the mosaic spans the path plus one frame (the disc is 0.94 of it).
  const cv::Mat image = cv::imread(path("mosaic.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.type(), CV_8UC1);
  const cv::Rect seen = cv::boundingRect(image > 0);
  const cv::Rect moved = cv::boundingRect(std::vector<cv::Point2f>(path_.begin(), path_.end()));
  std::printf("[mosaic cli] seen %dx%d px, path extent %dx%d px\n", seen.width, seen.height, moved.width,
              moved.height);
  EXPECT_GT(seen.width, 300 + 0.9 * moved.width - 20);
  EXPECT_GT(seen.height, 300 + 0.9 * moved.height - 20);
  EXPECT_LT(seen.width, 300 + moved.width + 20);
  EXPECT_NE(output_.find("mosaic: 200 frames"), std::string::npos) << output_;
}

TEST_F(MosaicCli, MjpgVideoGivesOneRowPerFrame) {
  const std::string video = path("frames.avi");
  cv::VideoWriter writer(video, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 80.0,
                         cv::Size(endoscan::test::kPcleFramePx, endoscan::test::kPcleFramePx), true);
  ASSERT_TRUE(writer.isOpened()) << "OpenCV's built-in MJPG writer cannot open " << video;
  writer.set(cv::VIDEOWRITER_PROP_QUALITY, 95.0);
  for (int i = 0; i < kFrames; ++i) {
    cv::Mat colour;
    cv::cvtColor(frame(i), colour, cv::COLOR_GRAY2BGR);
    writer.write(colour);
  }
  writer.release();
  ASSERT_EQ(mosaic({"--input", video, "--out", path("mosaic.png"), "--track", path("track.csv")}), 0) << output_;
  const TrackCheck check = check_track(track(), path_);
  std::printf("[mosaic cli] video: %d/%d valid, max error %.3f px (frame %ld)\n", check.valid, kFrames,
              check.max_error_px, check.worst_frame);
  EXPECT_GE(check.valid, kFrames * 98 / 100);
  EXPECT_LE(check.max_error_px, 2.5) << "frame " << check.worst_frame;
}

TEST_F(MosaicCli, SixteenBitFramesAreScaledToEightBits) {
  for (int i = 0; i < kFrames; ++i) {
    cv::Mat wide;
    frame(i).convertTo(wide, CV_16U, 16.0);  // 12-bit data in 16-bit files
    ASSERT_TRUE(cv::imwrite(path("frames/" + frame_name(i)), wide));
  }
  ASSERT_EQ(mosaic_default({"--max-frames", "120"}), 0) << output_;
  std::string header;
  const std::vector<TrackRow> rows = read_track(path("track.csv"), &header);
  ASSERT_EQ(rows.size(), 120U);
  const TrackCheck check = check_track(rows, path_);
  EXPECT_GE(check.valid, 118);
  EXPECT_LE(check.max_error_px, 1.5) << "frame " << check.worst_frame;
  EXPECT_NE(output_.find("scaled by 0.0625"), std::string::npos) << output_;
}

TEST_F(MosaicCli, WrongSizeAndGarbageFramesGiveInvalidRowsAndTheRestStaysAccurate) {
  write_frames();
  cv::Mat small;
  cv::resize(frame(60), small, cv::Size(200, 200));
  ASSERT_TRUE(cv::imwrite(path("frames/" + frame_name(60)), small));
  {
    std::ofstream garbage(path("frames/" + frame_name(120)), std::ios::binary | std::ios::trunc);
    std::mt19937 random(7);
    for (int i = 0; i < 5000; ++i) garbage.put(static_cast<char>(random() & 0xFF));
  }
  ASSERT_EQ(mosaic_default(), 0) << output_;
  const std::vector<TrackRow> rows = track();
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(rows[60].valid, 0);
  EXPECT_EQ(rows[120].valid, 0);
  const TrackCheck check = check_track(rows, path_);
  EXPECT_GE(check.valid, kFrames * 98 / 100);
  EXPECT_LE(check.max_error_px, 1.5) << "frame " << check.worst_frame;
  EXPECT_NE(output_.find("frame 60 (frame_0060.png): 200 x 200 px"), std::string::npos) << output_;
  EXPECT_NE(output_.find("frame 120 (frame_0120.png): cannot read it"), std::string::npos) << output_;
  EXPECT_NE(output_.find("unreadable 1"), std::string::npos) << output_;
  EXPECT_NE(output_.find("bad_input 1"), std::string::npos) << output_;
}

TEST_F(MosaicCli, FatalErrorsNameTheProblemAndExitNonZero) {
  const std::string missing = path("no_such_dir");
  EXPECT_EQ(mosaic({"--input", missing, "--out", path("m.png"), "--track", path("t.csv")}), 2);
  EXPECT_NE(output_.find("'" + missing + "': no such file"), std::string::npos) << output_;
  EXPECT_EQ(mosaic({"--input", path("frames"), "--out", path("m.png"), "--track", path("t.csv")}), 2);
  EXPECT_NE(output_.find("holds no image files"), std::string::npos) << output_;
  ASSERT_TRUE(cv::imwrite(path("frames/" + frame_name(0)), frame(0)));
  EXPECT_NE(mosaic({"--input", path("frames"), "--fov-um", "0", "--out", path("m.png"), "--track", path("t.csv")}), 0);
  EXPECT_NE(output_.find("--fov-um"), std::string::npos) << output_;
  EXPECT_EQ(mosaic({"--input", path("frames"), "--out", path("missing_dir/m.png"), "--track", path("t.csv")}), 2);
  EXPECT_NE(output_.find("does not exist or is not writable"), std::string::npos) << output_;
  EXPECT_EQ(mosaic({"--input", path("frames"), "--out", path("m.png"), "--track", path("missing_dir/t.csv")}), 2);
  EXPECT_NE(output_.find("--track '" + path("missing_dir/t.csv") + "': cannot write"), std::string::npos) << output_;
  EXPECT_FALSE(std::filesystem::exists(path("m.png")));
  std::ofstream(path("not_a_video.avi")) << "not a video";
  EXPECT_EQ(mosaic({"--input", path("not_a_video.avi"), "--out", path("m.png"), "--track", path("t.csv")}), 2);
  EXPECT_NE(output_.find("cannot open it as a video"), std::string::npos) << output_;
}

TEST_F(MosaicCli, LongInputShowsProgress) {
  write_frames();
  ASSERT_EQ(mosaic_default({"--progress-s", "0.05"}), 0) << output_;
  std::size_t lines = 0;
  for (std::size_t at = output_.find("progress: "); at != std::string::npos; at = output_.find("progress: ", at + 1)) {
    ++lines;
  }
  EXPECT_GE(lines, 10U) << output_;  // every 10 % at least
  EXPECT_NE(output_.find("progress: 200/200 frames (100 %)"), std::string::npos) << output_;
}

}  // namespace
