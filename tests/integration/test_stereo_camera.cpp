// The stereo_camera component as a real process: a recorded session in, the simulator's
// stereo topics out (equal stamps, bgr8, latched calibrated camera_info), and a camera that
// is missing keeps the process alive and retrying until it appears.
#include "child_process.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>

namespace {

using endoscan::test::ChildProcess;
using Image = sensor_msgs::msg::Image;
using CameraInfo = sensor_msgs::msg::CameraInfo;

constexpr double kStartS = 60.0;
constexpr int kFrames = 4;
const char* const kData = "/usr/share/doc/opencv-doc/examples/data/";
// Calibrated intrinsics written to the test's calibration file (values of a 640x480 camera).
constexpr double kFx = 535.25, kFy = 534.75, kCx = 321.5, kCy = 243.25;

std::vector<cv::Mat> chessboard_views(const char* side) {
  std::vector<cv::Mat> views;
  for (int i = 1; i <= kFrames; ++i) {
    views.push_back(cv::imread(std::string(kData) + side + "0" + std::to_string(i) + ".jpg",
                               cv::IMREAD_COLOR));
  }
  return views;
}

bool write_video(const std::string& path, const std::vector<cv::Mat>& frames) {
  cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                         frames.front().size());
  if (!writer.isOpened()) return false;
  for (const auto& frame : frames) writer.write(frame);
  return true;
}

std::string camera_yaml(const char* name, int width_px, int height_px, double tx) {
  std::ostringstream out;
  out << "  image_width: " << width_px << "\n  image_height: " << height_px
      << "\n  camera_name: " << name << "\n  camera_matrix: {rows: 3, cols: 3, data: [" << kFx
      << ", 0, " << kCx << ", 0, " << kFy << ", " << kCy << ", 0, 0, 1]}\n"
      << "  distortion_model: plumb_bob\n"
      << "  distortion_coefficients: {rows: 1, cols: 5, data: [-0.25, 0.1, 0.001, -0.002, 0]}\n"
      << "  rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
      << "  projection_matrix: {rows: 3, cols: 4, data: [" << kFx << ", 0, " << kCx << ", " << tx
      << ", 0, " << kFy << ", " << kCy << ", 0, 0, 0, 1, 0]}\n";
  return out.str();
}

// The first images received on one image topic, by stamp (ns); capped, as each is 0.9 MB.
struct ImageLog {
  std::mutex mutex;
  std::map<std::int64_t, Image> by_stamp;
  void add(const Image& image) {
    std::lock_guard<std::mutex> lock(mutex);
    if (by_stamp.size() >= 30) return;
    by_stamp[endoscan::core::from_time_msg(image.header().stamp())] = image;
  }
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return by_stamp.size();
  }
};

class StereoCamera : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() /
            ("endoscan_stereo_camera_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    std::filesystem::create_directories(dir_);
    lefts_ = chessboard_views("left");
    rights_ = chessboard_views("right");
    for (const auto& view : lefts_) ASSERT_FALSE(view.empty()) << "missing " << kData;
    for (const auto& view : rights_) ASSERT_FALSE(view.empty()) << "missing " << kData;
    domain_ = endoscan::test::random_domain_id();
    endoscan::core::ContextOptions options;
    options.domain_id = domain_;
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "stereo_camera_test",
                                                   endoscan::core::Params());
  }
  void TearDown() override {
    if (node_) node_->stop();
    std::filesystem::remove_all(dir_);
  }

  void write_session(const std::string& left, const std::string& right) {
    // Written aside and renamed, so a retrying camera never opens a half-written file.
    ASSERT_TRUE(write_video(dir_ + "/tmp_left.avi", lefts_));
    ASSERT_TRUE(write_video(dir_ + "/tmp_right.avi", rights_));
    std::filesystem::rename(dir_ + "/tmp_left.avi", left);
    std::filesystem::rename(dir_ + "/tmp_right.avi", right);
  }
  std::string write_calibration(int width_px, int height_px) {
    std::string path = dir_ + "/stereo.yaml";
    std::ofstream out(path);
    out << "left:\n" << camera_yaml("left", width_px, height_px, 0.0)
        << "right:\n" << camera_yaml("right", width_px, height_px, -kFx * 0.005)
        << "stereo:\n  rotation: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
        << "  translation_m: [-0.005, 0, 0]\n  rms_px: 0.2\n";
    return path;
  }
  std::unique_ptr<ChildProcess> start(std::vector<std::string> params) {
    std::vector<std::string> argv{ENDOSCAN_EXE, "run", "stereo_camera"};
    for (auto& param : params) {
      argv.emplace_back("-p");
      argv.push_back(std::move(param));
    }
    return std::make_unique<ChildProcess>(
        argv, std::map<std::string, std::string>{{"ROS_DOMAIN_ID", std::to_string(domain_)},
                                                 {"ROS_LOCALHOST_ONLY", "1"}});
  }
  void subscribe_images() {
    const auto qos = endoscan::core::QosProfile::sensor_data();
    left_sub_ = node_->create_subscription<Image>(
        "/stereo/left/image_raw", qos, [this](const Image& image) { left_.add(image); });
    right_sub_ = node_->create_subscription<Image>(
        "/stereo/right/image_raw", qos, [this](const Image& image) { right_.add(image); });
  }
  std::optional<CameraInfo> late_camera_info(const std::string& topic) {
    std::mutex mutex;
    std::optional<CameraInfo> info;
    auto sub = node_->create_subscription<CameraInfo>(
        topic, endoscan::core::QosProfile::latched(), [&](const CameraInfo& msg) {
          std::lock_guard<std::mutex> lock(mutex);
          info = msg;
        });
    endoscan::test::wait_until(
        [&] {
          std::lock_guard<std::mutex> lock(mutex);
          return info.has_value();
        },
        20.0);
    sub.reset();
    std::lock_guard<std::mutex> lock(mutex);
    return info;
  }
  // The index of the chessboard view `image` shows, or -1 if it matches none (PSNR).
  static int which_view(const Image& image, const std::vector<cv::Mat>& views) {
    const cv::Mat mat(static_cast<int>(image.height()), static_cast<int>(image.width()), CV_8UC3,
                      const_cast<std::uint8_t*>(image.data().data()), image.step());
    for (std::size_t i = 0; i < views.size(); ++i) {
      if (cv::PSNR(mat, views[i]) > 30.0) return static_cast<int>(i);
    }
    return -1;
  }

  std::string dir_;
  std::vector<cv::Mat> lefts_, rights_;
  int domain_ = 0;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  std::shared_ptr<endoscan::core::Subscription<Image>> left_sub_, right_sub_;
  ImageLog left_, right_;
};

TEST_F(StereoCamera, RecordedSessionGivesPairsWithEqualStampsAndCalibratedCameraInfo) {
  const std::string left = dir_ + "/left.avi", right = dir_ + "/right.avi";
  write_session(left, right);
  subscribe_images();
  node_->start();
  auto camera = start({"source.kind:=video_files", "source.left:=" + left,
                       "source.right:=" + right, "source.loop:=true",
                       "calibration_file:=" + write_calibration(640, 480)});
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] { return left_.size() >= 10 && right_.size() >= 10; }, kStartS))
      << camera->output();
  std::lock_guard<std::mutex> lock_left(left_.mutex);
  std::lock_guard<std::mutex> lock_right(right_.mutex);
  int paired = 0;
  for (const auto& [stamp_ns, image] : left_.by_stamp) {
    EXPECT_EQ(image.encoding(), "bgr8");
    EXPECT_EQ(image.width(), 640U);
    EXPECT_EQ(image.height(), 480U);
    EXPECT_EQ(image.step(), 640U * 3U);
    EXPECT_EQ(image.header().frame_id(), "camera");
    const auto match = right_.by_stamp.find(stamp_ns);
    if (match == right_.by_stamp.end()) continue;  // best effort: a right image may be lost
    ++paired;
    EXPECT_EQ(match->second.header().frame_id(), "camera_right");
    const int view = which_view(image, lefts_);
    EXPECT_GE(view, 0) << "left image is none of the recorded left views";
    EXPECT_EQ(which_view(match->second, rights_), view) << "pair with one stamp from two times";
  }
  EXPECT_GE(paired, 8) << "left and right images should share their stamps";
  EXPECT_TRUE(camera->running());
}

TEST_F(StereoCamera, CameraInfoIsLatchedWithTheCalibrationsIntrinsics) {
  const std::string left = dir_ + "/left.avi", right = dir_ + "/right.avi";
  write_session(left, right);
  auto camera = start({"source.kind:=video_files", "source.left:=" + left,
                       "source.right:=" + right,
                       "calibration_file:=" + write_calibration(640, 480)});
  node_->start();
  // Joins after the camera published: only a latched topic can still deliver.
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] { return camera->output().find("nothing more to publish") != std::string::npos; },
      kStartS))
      << camera->output();
  const auto left_info = late_camera_info("/stereo/left/camera_info");
  ASSERT_TRUE(left_info.has_value()) << camera->output();
  EXPECT_EQ(left_info->width(), 640U);
  EXPECT_EQ(left_info->height(), 480U);
  EXPECT_EQ(left_info->header().frame_id(), "camera");
  EXPECT_EQ(left_info->distortion_model(), "plumb_bob");
  const std::array<double, 9> k{kFx, 0, kCx, 0, kFy, kCy, 0, 0, 1};
  EXPECT_EQ(left_info->k(), k);
  ASSERT_EQ(left_info->d().size(), 5U);
  EXPECT_DOUBLE_EQ(left_info->d()[0], -0.25);
  const auto right_info = late_camera_info("/stereo/right/camera_info");
  ASSERT_TRUE(right_info.has_value());
  EXPECT_EQ(right_info->header().frame_id(), "camera_right");
  EXPECT_DOUBLE_EQ(right_info->p()[3], -kFx * 0.005);
  EXPECT_TRUE(camera->running()) << "the end of a recording must not end the process";
}

TEST_F(StereoCamera, ImageSizeOtherThanTheCalibrationsIsReportedNotPublished) {
  const std::string left = dir_ + "/left.avi", right = dir_ + "/right.avi";
  write_session(left, right);
  subscribe_images();
  node_->start();
  auto camera = start({"source.kind:=video_files", "source.left:=" + left,
                       "source.right:=" + right, "source.loop:=true",
                       "calibration_file:=" + write_calibration(720, 576)});
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] { return camera->output().find("not publishing") != std::string::npos; }, kStartS))
      << camera->output();
  EXPECT_NE(camera->output().find("640x480"), std::string::npos) << camera->output();
  EXPECT_EQ(left_.size(), 0U);
  EXPECT_TRUE(camera->running());
}

TEST_F(StereoCamera, MissingCameraKeepsTheProcessAliveAndRetrying) {
  const std::string missing = "/dev/video_missing_" + std::to_string(::getpid());
  auto camera = start({"source.left:=" + missing + "_l", "source.right:=" + missing + "_r",
                       "retry_period_s:=0.1"});
  auto retries = [&] {
    const std::string output = camera->output();
    int count = 0;
    for (auto at = output.find("retrying"); at != std::string::npos;
         at = output.find("retrying", at + 1)) {
      ++count;
    }
    return count;
  };
  ASSERT_TRUE(endoscan::test::wait_until([&] { return retries() >= 3; }, kStartS))
      << camera->output();
  EXPECT_NE(camera->output().find(missing + "_l"), std::string::npos) << camera->output();
  EXPECT_TRUE(camera->running());
}

TEST_F(StereoCamera, RecordingThatAppearsLaterStartsFlowing) {
  const std::string left = dir_ + "/late_left.avi", right = dir_ + "/late_right.avi";
  subscribe_images();
  node_->start();
  auto camera = start({"source.kind:=video_files", "source.left:=" + left,
                       "source.right:=" + right, "source.loop:=true", "retry_period_s:=0.1"});
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] { return camera->output().find("retrying") != std::string::npos; }, kStartS))
      << camera->output();
  write_session(left, right);
  ASSERT_TRUE(endoscan::test::wait_until([&] { return left_.size() >= 3; }, kStartS))
      << camera->output();
  EXPECT_NE(camera->output().find("opened video files"), std::string::npos) << camera->output();
}

TEST_F(StereoCamera, UnreadableCalibrationFileStopsStartUpNamingTheKey) {
  auto camera = start({"source.kind:=video_files", "source.left:=a.avi", "source.right:=b.avi",
                       "calibration_file:=" + dir_ + "/no_such_calibration.yaml"});
  EXPECT_NE(camera->wait(30.0), 0);
  EXPECT_NE(camera->output().find("calibration_file"), std::string::npos) << camera->output();
  EXPECT_NE(camera->output().find("no_such_calibration.yaml"), std::string::npos)
      << camera->output();
}

}  // namespace
