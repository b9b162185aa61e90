#pragma once
/// @file stereo_source.hpp
/// Where stereo pairs come from: two devices, one packed device, or two recorded files.

#include "endoscan/core/status.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace endoscan::stereo {

/// How the two views reach us (config `source.kind`).
enum class SourceKind {
  kTwoDevices,      ///< two captures (V4L2 devices, indices or URLs), one per eye
  kSideBySide,      ///< one capture, left eye in the left half, right eye in the right half
  kLineInterlaced,  ///< one capture, left eye on even rows, right eye on odd rows
  kVideoFiles,      ///< two recorded video files, one per eye
};

/// "two_devices", "side_by_side", "line_interlaced", "video_files".
const char* to_string(SourceKind kind);
/// False if `text` is none of the names above.
bool parse(const std::string& text, SourceKind* out);

/// One stereo pair: both views taken as close in time as the hardware allows, one stamp.
struct StereoPair {
  cv::Mat left;               ///< bgr8
  cv::Mat right;              ///< bgr8
  std::int64_t stamp_ns = 0;  ///< clock time just after both frames were grabbed
  std::uint64_t index = 0;    ///< pairs delivered by this source since it was opened
};

/// What to open and how. Defaults are a laparoscope on two V4L2 devices at 25 Hz.
struct StereoSourceOptions {
  SourceKind kind = SourceKind::kTwoDevices;
  /// Device path (/dev/video0), index ("0"), URL or file; the single capture of packed kinds.
  std::string left = "/dev/video0";
  /// Second device or file; unused by side_by_side and line_interlaced.
  std::string right = "/dev/video1";
  /// video_files only: rewind both files at the end instead of reporting the end.
  bool loop = false;
  /// Frame size asked of live devices (for packed kinds the packed frame); 0 = device default.
  int width_px = 0;
  int height_px = 0;
  /// Frame rate asked of live devices; files are paced by the caller.
  double rate_hz = 25.0;
  /// Clock that stamps pairs (the node's clock in the component); empty = system clock.
  std::function<std::int64_t()> now_ns;
};

/// A source of stereo pairs. open() and grab() never throw: a missing device, a device that
/// stops delivering or the end of a recording comes back as an error Status whose message
/// says what to check. After a failed grab() the source is closed and may be opened again,
/// unless finished() says the stream has ended for good (a non-looping recording).
class StereoSource {
 public:
  virtual ~StereoSource() = default;
  virtual core::Status open() = 0;
  /// Grabs both views first and retrieves them after, so they are as close in time as
  /// possible, and stamps the pair once.
  virtual core::Status grab(StereoPair* pair) = 0;
  virtual void close() = 0;
  virtual bool is_open() const = 0;
  /// True once the stream has ended and reopening would not help (end of a recording).
  virtual bool finished() const { return false; }
  /// What this source reads, for log lines ("video files a.avi + b.avi").
  virtual std::string describe() const = 0;
};

/// Now on `options.now_ns`, or the system clock when it is empty.
std::int64_t stamp_now_ns(const StereoSourceOptions& options);

/// The source `options.kind` asks for, not yet opened.
std::unique_ptr<StereoSource> make_stereo_source(const StereoSourceOptions& options);

}  // namespace endoscan::stereo
