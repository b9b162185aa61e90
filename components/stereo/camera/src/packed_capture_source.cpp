#include "endoscan/stereo/packed_capture_source.hpp"

#include "endoscan/stereo/capture_opener.hpp"
#include "endoscan/stereo/frame_checks.hpp"

#include <utility>

namespace endoscan::stereo {

using core::Status;

PackedCaptureSource::PackedCaptureSource(StereoSourceOptions options)
    : options_(std::move(options)),
      packing_(options_.kind == SourceKind::kLineInterlaced ? FramePacking::kLineInterlaced
                                                            : FramePacking::kSideBySide),
      is_file_(!is_v4l2_address(options_.left) && !is_stream_address(options_.left)) {}

Status PackedCaptureSource::open() {
  close();
  finished_ = false;
  const CaptureRequest request{options_.width_px, options_.height_px, options_.rate_hz};
  if (Status status = open_capture(options_.left, request, &capture_); !status) return status;
  open_ = true;
  next_index_ = 0;
  return Status::ok();
}

void PackedCaptureSource::close() {
  capture_.release();
  open_ = false;
}

std::string PackedCaptureSource::describe() const {
  return std::string(to_string(options_.kind)) + (is_file_ ? " video file " : " camera ") +
         options_.left;
}

Status PackedCaptureSource::grab(StereoPair* pair) {
  if (!open_) return Status::error(finished_ ? "the recording has ended" : "source not open");
  cv::Mat frame;
  if (Status status = read_frame(&frame); !status) return status;
  pair->stamp_ns = stamp_now_ns(options_);
  if (Status status = ensure_bgr8(&frame); !status) return status;
  if (Status status = split_frame(frame, packing_, &pair->left, &pair->right); !status) {
    return Status::error(describe() + ": " + status.message());
  }
  pair->index = next_index_++;
  return Status::ok();
}

Status PackedCaptureSource::read_frame(cv::Mat* frame) {
  if (capture_.read(*frame) && !frame->empty()) return Status::ok();
  if (!is_file_) {
    close();
    return Status::error(describe() + " stopped delivering frames (check the cable and the "
                                      "video source)");
  }
  if (options_.loop) {
    if (Status reopened = open(); !reopened) return reopened;
    if (capture_.read(*frame) && !frame->empty()) return Status::ok();
  }
  close();
  finished_ = true;
  return Status::error("end of " + describe() + " (set source.loop to replay)");
}

}  // namespace endoscan::stereo
