#include "endoscan/stereo/capture_opener.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>

namespace endoscan::stereo {
namespace {

using core::Status;

bool is_index(const std::string& address) {
  return !address.empty() && address.size() < 4 &&
         std::all_of(address.begin(), address.end(),
                     [](unsigned char c) { return std::isdigit(c) != 0; });
}

// Checked before opening so the message names the real cause; V4L2 and FFmpeg only say
// "can't open".
Status check_readable(const std::string& path, const char* what, const char* hint) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    return Status::error(std::string(what) + " " + path + " does not exist (" + hint + ")");
  }
  if (::access(path.c_str(), R_OK) != 0) {
    return Status::error(std::string(what) + " " + path +
                         " exists but is not readable: permission denied (for a camera, add "
                         "the user to the 'video' group)");
  }
  return Status::ok();
}

void apply_request(const CaptureRequest& request, cv::VideoCapture* capture) {
  if (request.width_px > 0) capture->set(cv::CAP_PROP_FRAME_WIDTH, request.width_px);
  if (request.height_px > 0) capture->set(cv::CAP_PROP_FRAME_HEIGHT, request.height_px);
  if (request.rate_hz > 0.0) capture->set(cv::CAP_PROP_FPS, request.rate_hz);
  // A live camera read at our rate must not hand out frames that waited in a queue.
  capture->set(cv::CAP_PROP_BUFFERSIZE, 1);
}

bool open_with(const std::string& address, int api, cv::VideoCapture* capture) {
  try {
    if (is_index(address)) return capture->open(std::stoi(address), api);
    return capture->open(address, api);
  } catch (const cv::Exception&) {
    return false;  // some backends throw on names they cannot parse; reported below
  }
}

}  // namespace

bool is_v4l2_address(const std::string& address) {
  return is_index(address) || address.rfind("/dev/", 0) == 0;
}

bool is_stream_address(const std::string& address) {
  return address.find("://") != std::string::npos || address.find('!') != std::string::npos;
}

Status open_capture(const std::string& address, const CaptureRequest& request,
                    cv::VideoCapture* capture) {
  if (address.empty()) return Status::error("no device or file given");
  capture->release();
  if (is_v4l2_address(address)) {
    if (!is_index(address)) {
      Status readable = check_readable(address, "camera device",
                                       "check the device path (ls /dev/video*) and the cable");
      if (!readable) return readable;
    }
    if (!open_with(address, cv::CAP_V4L2, capture)) {
      return Status::error("could not open camera " + address +
                           " with V4L2 (in use by another program? check with v4l2-ctl "
                           "--list-devices)");
    }
    apply_request(request, capture);
    return Status::ok();
  }
  if (is_stream_address(address)) {
    if (!open_with(address, cv::CAP_ANY, capture)) {
      return Status::error("could not open stream " + address + " (check the URL and network)");
    }
    apply_request(request, capture);
    return Status::ok();
  }
  Status readable = check_readable(address, "video file", "check the path");
  if (!readable) return readable;
  if (!open_with(address, cv::CAP_FFMPEG, capture) && !open_with(address, cv::CAP_ANY, capture)) {
    return Status::error("could not decode video file " + address +
                         " (not a video, or a codec OpenCV lacks)");
  }
  return Status::ok();
}

}  // namespace endoscan::stereo
