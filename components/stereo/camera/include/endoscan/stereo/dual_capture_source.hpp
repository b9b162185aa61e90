#pragma once
/// @file dual_capture_source.hpp
/// Stereo from two captures: two devices, or two recorded video files.

#include "endoscan/stereo/stereo_source.hpp"

#include <opencv2/videoio.hpp>

namespace endoscan::stereo {

/// One capture per eye (kinds two_devices and video_files). grab() calls grab() on both
/// captures before retrieve() on either, so the two exposures are as close as the devices
/// allow, then stamps the pair. With video files the end of either file ends the stream
/// (pairs stay in step): with `loop` both files are rewound, otherwise finished() turns true.
class DualCaptureSource : public StereoSource {
 public:
  explicit DualCaptureSource(StereoSourceOptions options);

  core::Status open() override;
  core::Status grab(StereoPair* pair) override;
  void close() override;
  bool is_open() const override { return open_; }
  bool finished() const override { return finished_; }
  std::string describe() const override;

 private:
  bool is_files() const { return options_.kind == SourceKind::kVideoFiles; }
  bool grab_both();
  core::Status end_of_stream();
  core::Status retrieve_both(StereoPair* pair);

  StereoSourceOptions options_;
  cv::VideoCapture left_;
  cv::VideoCapture right_;
  bool open_ = false;
  bool finished_ = false;
  std::uint64_t next_index_ = 0;
};

}  // namespace endoscan::stereo
