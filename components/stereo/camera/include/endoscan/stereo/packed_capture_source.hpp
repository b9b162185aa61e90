#pragma once
/// @file packed_capture_source.hpp
/// Stereo from one capture that carries both eyes in each frame.

#include "endoscan/stereo/frame_packing.hpp"
#include "endoscan/stereo/stereo_source.hpp"

#include <opencv2/videoio.hpp>

namespace endoscan::stereo {

/// One capture whose frames hold both views (kinds side_by_side and line_interlaced), as
/// the 3D outputs of many stereo laparoscope towers deliver them. Both views come from the
/// same frame, so they share an exposure by construction. A file given as the capture
/// behaves as in DualCaptureSource (loop, or finished() at the end).
class PackedCaptureSource : public StereoSource {
 public:
  explicit PackedCaptureSource(StereoSourceOptions options);

  core::Status open() override;
  core::Status grab(StereoPair* pair) override;
  void close() override;
  bool is_open() const override { return open_; }
  bool finished() const override { return finished_; }
  std::string describe() const override;

 private:
  core::Status read_frame(cv::Mat* frame);

  StereoSourceOptions options_;
  FramePacking packing_;
  cv::VideoCapture capture_;
  bool is_file_ = false;
  bool open_ = false;
  bool finished_ = false;
  std::uint64_t next_index_ = 0;
};

}  // namespace endoscan::stereo
