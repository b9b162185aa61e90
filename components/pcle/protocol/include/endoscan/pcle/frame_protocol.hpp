#pragma once
/// @file frame_protocol.hpp
/// Wire framing of the endomicroscope frame server (components/sim/FRAME_SERVER.md), shared
/// by the simulator (encoder) and pcle_bridge (decoder) without either linking the other: a
/// 36-byte little-endian header, then the pixels row-major.

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::pcle {

enum class PixelFormat : std::uint16_t { mono8 = 1, mono16 = 2 };

inline constexpr std::size_t kFrameHeaderBytes = 36;
inline constexpr std::uint16_t kFrameProtocolVersion = 1;
inline constexpr char kFrameMagic[4] = {'P', 'C', 'L', 'E'};

std::size_t bytes_per_pixel(PixelFormat format);

/// Header fields in wire order (magic first, implicit).
struct FrameHeader {
  std::uint16_t version = kFrameProtocolVersion;
  PixelFormat pixel_format = PixelFormat::mono8;
  std::uint64_t sequence = 0;      ///< frame counter of the server, +1 per frame
  std::int64_t timestamp_ns = 0;   ///< simulation/ROS time of the exposure midpoint
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t payload_bytes = 0; ///< = width * height * bytes_per_pixel
};

/// A decoded frame; mono16 pixels stay little-endian bytes as on the wire.
struct Frame {
  FrameHeader header;
  std::vector<std::uint8_t> pixels;
  std::uint64_t stream_offset = 0;  ///< where its header started in the decoder's input

  /// A view (no copy) as CV_8UC1 / CV_16UC1 (mono16 needs a little-endian host).
  cv::Mat image() const;
};

/// Writes the 36-byte header. Throws std::invalid_argument if payload_bytes does not match.
void encode_header(const FrameHeader& header, std::uint8_t* out);
/// Appends header + pixels to `out`; `pixels_size` must equal header.payload_bytes.
void encode_frame(const FrameHeader& header, const std::uint8_t* pixels, std::size_t pixels_size,
                  std::vector<std::uint8_t>& out);
/// A mono8 (CV_8UC1) or mono16 (CV_16UC1) image as one wire frame.
std::vector<std::uint8_t> encode_frame(const cv::Mat& image, std::uint64_t sequence,
                                       std::int64_t timestamp_ns);

/// Limits that make a corrupt header an error instead of a huge allocation.
struct FrameDecoderConfig {
  std::uint32_t max_width = 8192;
  std::uint32_t max_height = 8192;
  std::size_t max_payload_bytes = 64u << 20;  ///< 64 MiB
  /// While a payload accumulates, look in it for a complete valid header: if one is there the
  /// frame was cut short by the sender (it restarted mid-frame), so drop it and resynchronise
  /// at once instead of swallowing the next frame as payload. A false alarm needs "PCLE" plus
  /// a consistent header inside pixel data: ~2^-60 per position.
  bool detect_truncation = true;
};

/// A problem in the byte stream; the decoder has already skipped past it.
struct DecodeError {
  enum class Kind { bad_magic, bad_version, bad_format, size_mismatch, too_large, truncated };
  Kind kind;
  std::uint64_t stream_offset;  ///< where the bad bytes started
  std::uint64_t skipped_bytes;  ///< how many bytes were thrown away to resynchronise
  std::string message;
};

/// Number of DecodeError kinds, for per-kind counters indexed by static_cast<size_t>(kind).
inline constexpr std::size_t kDecodeErrorKinds = 6;
/// The kind as in FRAME_SERVER.md ("bad_magic", ..., "truncated").
const char* decode_error_name(DecodeError::Kind kind);

struct FrameDecoderStats {
  std::uint64_t bytes_in = 0;
  std::uint64_t frames = 0;
  std::uint64_t errors = 0;
  std::uint64_t bytes_skipped = 0;
};

/// Incremental decoder for a TCP byte stream of frames (what the pcle_bridge client runs).
/// feed() any chunking of the stream; complete frames and errors come out in stream order
/// through pop(). On a bad magic, an unknown version or format, a payload size that does not
/// match width x height x format, or a header over the limits, it reports one DecodeError and
/// resynchronises by scanning for the next "PCLE" whose header is valid. end_of_stream()
/// reports a frame left incomplete as `truncated`. Memory is bounded by one frame plus the
/// largest chunk fed.
class FrameDecoder {
 public:
  /// One decoded item: exactly one of the two is set.
  struct Item {
    std::optional<Frame> frame;
    std::optional<DecodeError> error;
  };

  explicit FrameDecoder(const FrameDecoderConfig& config = {});

  void feed(const void* data, std::size_t size);
  std::optional<Item> pop();
  /// The peer closed: a partial frame in the buffer becomes a `truncated` error.
  void end_of_stream();
  /// Bytes buffered but not yet part of a frame or an error.
  std::size_t pending_bytes() const { return buffer_.size() - read_; }
  const FrameDecoderStats& stats() const { return stats_; }

 private:
  void parse();
  bool parse_one();
  std::optional<DecodeError> check_header(const FrameHeader& h, std::uint64_t offset) const;
  bool valid_header_at(std::size_t pos) const;
  bool check_truncation(const FrameHeader& h);
  std::size_t find_magic(std::size_t from, std::size_t end) const;
  void start_resync(DecodeError error);
  bool continue_resync();
  void emit_error(DecodeError error);
  void compact();

  FrameDecoderConfig config_;
  std::vector<std::uint8_t> buffer_;
  std::size_t read_ = 0;          ///< first unconsumed byte of buffer_
  std::uint64_t base_offset_ = 0; ///< stream offset of buffer_[0]
  std::size_t scanned_to_ = 0;    ///< bytes after read_ already searched for an embedded header
  std::optional<DecodeError> resync_error_;  ///< set while skipping to the next magic
  std::deque<Item> items_;
  FrameDecoderStats stats_;
};

/// Parses a header at `data` (>= kFrameHeaderBytes); nullopt and `error` if the magic is wrong.
std::optional<FrameHeader> decode_header(const std::uint8_t* data, std::string* error = nullptr);

}  // namespace endoscan::pcle
