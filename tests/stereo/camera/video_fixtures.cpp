#include "video_fixtures.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <unistd.h>

#include <atomic>
#include <filesystem>

namespace endoscan::stereo::test {
namespace {

constexpr int kBlockPx = 8;
constexpr int kBits = 8;
constexpr int kBitRow = 16;

cv::Rect bit_block(int bit) { return {bit * kBlockPx, kBitRow, kBlockPx, kBlockPx}; }

}  // namespace

cv::Mat id_frame(int id, const cv::Size& size) {
  cv::Mat frame(size, CV_8UC3, cv::Scalar(40, 90, 160));
  for (int bit = 0; bit < kBits; ++bit) {
    const bool on = ((id >> bit) & 1) != 0;
    frame(bit_block(bit)).setTo(on ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0));
  }
  return frame;
}

int decode_id(const cv::Mat& frame) {
  if (frame.cols < kBits * kBlockPx || frame.rows < kBitRow + kBlockPx) return -1;
  int id = 0;
  for (int bit = 0; bit < kBits; ++bit) {
    // The block's centre: its edges may ring after compression.
    const cv::Rect block = bit_block(bit);
    const cv::Rect centre(block.x + 2, block.y + 2, block.width - 4, block.height - 4);
    const double mean = cv::mean(frame(centre))[0];
    if (mean > 60.0 && mean < 195.0) return -1;
    if (mean >= 195.0) id |= 1 << bit;
  }
  return id;
}

std::string make_temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  const auto path = std::filesystem::temp_directory_path() /
                    ("endoscan_cam_" + tag + "_" + std::to_string(::getpid()) + "_" +
                     std::to_string(counter++));
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
  return path.string();
}

bool write_video(const std::string& path, const std::vector<cv::Mat>& frames) {
  if (frames.empty()) return false;
  cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                         frames.front().size());
  if (!writer.isOpened()) return false;
  for (const auto& frame : frames) writer.write(frame);
  writer.release();
  return true;
}

std::vector<cv::Mat> id_frames(int first, int count, const cv::Size& size) {
  std::vector<cv::Mat> frames;
  frames.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) frames.push_back(id_frame(first + i, size));
  return frames;
}

}  // namespace endoscan::stereo::test
