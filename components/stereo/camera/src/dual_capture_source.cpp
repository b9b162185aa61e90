#include "endoscan/stereo/dual_capture_source.hpp"

#include "endoscan/stereo/capture_opener.hpp"
#include "endoscan/stereo/frame_checks.hpp"

#include <utility>

namespace endoscan::stereo {

using core::Status;

DualCaptureSource::DualCaptureSource(StereoSourceOptions options) : options_(std::move(options)) {}

Status DualCaptureSource::open() {
  close();
  finished_ = false;
  if (options_.kind == SourceKind::kTwoDevices && options_.left == options_.right) {
    return Status::error("left and right are the same device " + options_.left +
                         " (a device can be opened once; for one packed device use "
                         "side_by_side or line_interlaced)");
  }
  const CaptureRequest request{options_.width_px, options_.height_px, options_.rate_hz};
  if (Status left = open_capture(options_.left, request, &left_); !left) {
    return Status::error("left: " + left.message());
  }
  if (Status right = open_capture(options_.right, request, &right_); !right) {
    left_.release();
    return Status::error("right: " + right.message());
  }
  open_ = true;
  next_index_ = 0;
  return Status::ok();
}

void DualCaptureSource::close() {
  left_.release();
  right_.release();
  open_ = false;
}

std::string DualCaptureSource::describe() const {
  return std::string(is_files() ? "video files " : "cameras ") + options_.left + " + " +
         options_.right;
}

Status DualCaptureSource::grab(StereoPair* pair) {
  if (!open_) return Status::error(finished_ ? "the recording has ended" : "source not open");
  if (!grab_both()) {
    if (!is_files()) {
      close();
      return Status::error(describe() + " stopped delivering frames (check the cable and the "
                                        "camera's power; dmesg shows USB resets)");
    }
    if (!options_.loop) return end_of_stream();
    // Reopening rewinds every container reliably; seeking does not with all codecs.
    if (Status reopened = open(); !reopened) return reopened;
    if (!grab_both()) return end_of_stream();
  }
  pair->stamp_ns = stamp_now_ns(options_);
  return retrieve_both(pair);
}

bool DualCaptureSource::grab_both() {
  // Both grabs before either retrieve: decoding after both exposures keeps them close.
  const bool left_ok = left_.grab();
  const bool right_ok = right_.grab();
  return left_ok && right_ok;
}

Status DualCaptureSource::end_of_stream() {
  close();
  finished_ = true;
  return Status::error("end of " + describe() + " (set source.loop to replay)");
}

Status DualCaptureSource::retrieve_both(StereoPair* pair) {
  if (!left_.retrieve(pair->left) || pair->left.empty()) {
    close();
    return Status::error("could not decode the left frame of " + describe());
  }
  if (!right_.retrieve(pair->right) || pair->right.empty()) {
    close();
    return Status::error("could not decode the right frame of " + describe());
  }
  if (Status status = ensure_bgr8(&pair->left); !status) {
    return Status::error("left: " + status.message());
  }
  if (Status status = ensure_bgr8(&pair->right); !status) {
    return Status::error("right: " + status.message());
  }
  pair->index = next_index_++;
  return Status::ok();
}

}  // namespace endoscan::stereo
