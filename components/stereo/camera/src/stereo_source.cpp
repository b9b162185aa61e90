#include "endoscan/stereo/stereo_source.hpp"

#include "endoscan/stereo/dual_capture_source.hpp"
#include "endoscan/stereo/packed_capture_source.hpp"

#include <array>
#include <chrono>
#include <utility>

namespace endoscan::stereo {
namespace {

struct KindName {
  SourceKind kind;
  const char* name;
};
constexpr std::array<KindName, 4> kKindNames{{{SourceKind::kTwoDevices, "two_devices"},
                                              {SourceKind::kSideBySide, "side_by_side"},
                                              {SourceKind::kLineInterlaced, "line_interlaced"},
                                              {SourceKind::kVideoFiles, "video_files"}}};

}  // namespace

const char* to_string(SourceKind kind) {
  for (const auto& entry : kKindNames) {
    if (entry.kind == kind) return entry.name;
  }
  return "unknown";
}

bool parse(const std::string& text, SourceKind* out) {
  for (const auto& entry : kKindNames) {
    if (text == entry.name) {
      *out = entry.kind;
      return true;
    }
  }
  return false;
}

std::int64_t stamp_now_ns(const StereoSourceOptions& options) {
  if (options.now_ns) return options.now_ns();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::unique_ptr<StereoSource> make_stereo_source(const StereoSourceOptions& options) {
  if (options.kind == SourceKind::kSideBySide || options.kind == SourceKind::kLineInterlaced) {
    return std::make_unique<PackedCaptureSource>(options);
  }
  return std::make_unique<DualCaptureSource>(options);
}

}  // namespace endoscan::stereo
