#include "endoscan/pcle/frame_protocol.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace endoscan::pcle {
namespace {

constexpr std::size_t kCompactThreshold = 1u << 16;

// Explicit little-endian byte order, whatever the host is.
template <class T>
void put_le(std::uint8_t*& out, T value) {
  auto bits = static_cast<std::uint64_t>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i) *out++ = static_cast<std::uint8_t>(bits >> (8 * i));
}

template <class T>
T get_le(const std::uint8_t*& in) {
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) bits |= static_cast<std::uint64_t>(*in++) << (8 * i);
  return static_cast<T>(bits);
}

std::uint64_t expected_payload(const FrameHeader& h) {
  const auto format = static_cast<std::uint16_t>(h.pixel_format);
  const std::uint64_t bpp = format == 1 ? 1 : format == 2 ? 2 : 0;
  return static_cast<std::uint64_t>(h.width) * h.height * bpp;
}

bool is_magic(const std::uint8_t* p, std::size_t n) {
  return std::memcmp(p, kFrameMagic, std::min<std::size_t>(n, 4)) == 0;
}

}  // namespace

std::size_t bytes_per_pixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::mono8: return 1;
    case PixelFormat::mono16: return 2;
  }
  throw std::invalid_argument("bytes_per_pixel: unknown pixel format");
}

const char* decode_error_name(DecodeError::Kind kind) {
  switch (kind) {
    case DecodeError::Kind::bad_magic: return "bad_magic";
    case DecodeError::Kind::bad_version: return "bad_version";
    case DecodeError::Kind::bad_format: return "bad_format";
    case DecodeError::Kind::size_mismatch: return "size_mismatch";
    case DecodeError::Kind::too_large: return "too_large";
    case DecodeError::Kind::truncated: return "truncated";
  }
  return "unknown";
}

cv::Mat Frame::image() const {
  const int type = header.pixel_format == PixelFormat::mono16 ? CV_16UC1 : CV_8UC1;
  if (pixels.size() != expected_payload(header) || pixels.empty()) return {};
  return cv::Mat(static_cast<int>(header.height), static_cast<int>(header.width), type,
                 const_cast<std::uint8_t*>(pixels.data()));
}

void encode_header(const FrameHeader& h, std::uint8_t* out) {
  if (h.width == 0 || h.height == 0 || h.payload_bytes != expected_payload(h)) {
    throw std::invalid_argument("encode_header: payload_bytes must be width * height * bytes per pixel (> 0)");
  }
  std::memcpy(out, kFrameMagic, 4);
  out += 4;
  put_le(out, h.version);
  put_le(out, static_cast<std::uint16_t>(h.pixel_format));
  put_le(out, h.sequence);
  put_le(out, h.timestamp_ns);
  put_le(out, h.width);
  put_le(out, h.height);
  put_le(out, h.payload_bytes);
}

void encode_frame(const FrameHeader& header, const std::uint8_t* pixels, std::size_t pixels_size,
                  std::vector<std::uint8_t>& out) {
  if (pixels_size != header.payload_bytes || (pixels_size > 0 && pixels == nullptr)) {
    throw std::invalid_argument("encode_frame: pixel buffer size differs from payload_bytes");
  }
  const std::size_t start = out.size();
  out.resize(start + kFrameHeaderBytes + pixels_size);
  encode_header(header, out.data() + start);
  std::memcpy(out.data() + start + kFrameHeaderBytes, pixels, pixels_size);
}

std::vector<std::uint8_t> encode_frame(const cv::Mat& image, std::uint64_t sequence,
                                       std::int64_t timestamp_ns) {
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_16UC1)) {
    throw std::invalid_argument("encode_frame: image must be a non-empty CV_8UC1 or CV_16UC1");
  }
  FrameHeader h;
  h.pixel_format = image.type() == CV_8UC1 ? PixelFormat::mono8 : PixelFormat::mono16;
  h.sequence = sequence;
  h.timestamp_ns = timestamp_ns;
  h.width = static_cast<std::uint32_t>(image.cols);
  h.height = static_cast<std::uint32_t>(image.rows);
  h.payload_bytes = static_cast<std::uint32_t>(expected_payload(h));
  std::vector<std::uint8_t> out(kFrameHeaderBytes + h.payload_bytes);
  encode_header(h, out.data());
  std::uint8_t* dst = out.data() + kFrameHeaderBytes;
  const std::size_t row_bytes = image.cols * image.elemSize();
  for (int r = 0; r < image.rows; ++r, dst += row_bytes) {
    if (h.pixel_format == PixelFormat::mono8) {
      std::memcpy(dst, image.ptr(r), row_bytes);
    } else {
      const auto* src = image.ptr<std::uint16_t>(r);
      std::uint8_t* p = dst;
      for (int c = 0; c < image.cols; ++c) put_le(p, src[c]);
    }
  }
  return out;
}

std::optional<FrameHeader> decode_header(const std::uint8_t* data, std::string* error) {
  if (!is_magic(data, 4)) {
    if (error) *error = "bad magic (expected \"PCLE\")";
    return std::nullopt;
  }
  const std::uint8_t* in = data + 4;
  FrameHeader h;
  h.version = get_le<std::uint16_t>(in);
  h.pixel_format = static_cast<PixelFormat>(get_le<std::uint16_t>(in));
  h.sequence = get_le<std::uint64_t>(in);
  h.timestamp_ns = get_le<std::int64_t>(in);
  h.width = get_le<std::uint32_t>(in);
  h.height = get_le<std::uint32_t>(in);
  h.payload_bytes = get_le<std::uint32_t>(in);
  return h;
}

// ---------------------------------------------------------------------------------------

FrameDecoder::FrameDecoder(const FrameDecoderConfig& config) : config_(config) {
  if (config.max_width == 0 || config.max_height == 0 || config.max_payload_bytes == 0) {
    throw std::invalid_argument("FrameDecoderConfig: max_width, max_height and max_payload_bytes must be > 0");
  }
}

void FrameDecoder::feed(const void* data, std::size_t size) {
  if (size == 0) return;
  if (data == nullptr) throw std::invalid_argument("FrameDecoder::feed: null data");
  compact();
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  buffer_.insert(buffer_.end(), bytes, bytes + size);
  stats_.bytes_in += size;
  parse();
}

std::optional<FrameDecoder::Item> FrameDecoder::pop() {
  if (items_.empty()) return std::nullopt;
  Item item = std::move(items_.front());
  items_.pop_front();
  return item;
}

void FrameDecoder::end_of_stream() {
  const std::size_t left = pending_bytes();
  if (resync_error_) {
    resync_error_->skipped_bytes += left;
    stats_.bytes_skipped += left;
    emit_error(std::move(*resync_error_));
    resync_error_.reset();
  } else if (left > 0) {
    stats_.bytes_skipped += left;
    emit_error({DecodeError::Kind::truncated, base_offset_ + read_, left,
                "stream ended " + std::to_string(left) + " bytes into a frame"});
  }
  buffer_.clear();
  read_ = 0;
  base_offset_ += left;
  scanned_to_ = 0;
}

void FrameDecoder::parse() {
  while (parse_one()) {
  }
}

bool FrameDecoder::parse_one() {
  if (resync_error_ && !continue_resync()) return false;
  const std::size_t avail = pending_bytes();
  if (avail == 0) return false;
  const std::uint8_t* p = buffer_.data() + read_;
  if (!is_magic(p, avail)) {
    start_resync({DecodeError::Kind::bad_magic, base_offset_ + read_, 0, "bad magic (expected \"PCLE\")"});
    return true;
  }
  if (avail < kFrameHeaderBytes) return false;
  const FrameHeader h = *decode_header(p);
  if (auto error = check_header(h, base_offset_ + read_)) {
    start_resync(std::move(*error));
    return true;
  }
  const std::size_t total = kFrameHeaderBytes + h.payload_bytes;
  if (avail < total) return config_.detect_truncation && check_truncation(h);
  Frame frame;
  frame.header = h;
  frame.stream_offset = base_offset_ + read_;
  frame.pixels.assign(p + kFrameHeaderBytes, p + total);
  read_ += total;
  scanned_to_ = 0;
  ++stats_.frames;
  items_.push_back({std::move(frame), std::nullopt});
  return true;
}

std::optional<DecodeError> FrameDecoder::check_header(const FrameHeader& h, std::uint64_t offset) const {
  using Kind = DecodeError::Kind;
  const auto format = static_cast<std::uint16_t>(h.pixel_format);
  if (h.version != kFrameProtocolVersion) {
    return DecodeError{Kind::bad_version, offset, 0, "unsupported version " + std::to_string(h.version)};
  }
  if (format != 1 && format != 2) {
    return DecodeError{Kind::bad_format, offset, 0, "unknown pixel_format " + std::to_string(format)};
  }
  if (h.width > config_.max_width || h.height > config_.max_height || h.payload_bytes > config_.max_payload_bytes) {
    return DecodeError{Kind::too_large, offset, 0,
                       "frame " + std::to_string(h.width) + "x" + std::to_string(h.height) + " (" +
                           std::to_string(h.payload_bytes) + " bytes) exceeds the decoder's limits"};
  }
  if (h.width == 0 || h.height == 0 || h.payload_bytes != expected_payload(h)) {
    return DecodeError{Kind::size_mismatch, offset, 0,
                       "payload_bytes " + std::to_string(h.payload_bytes) + " != " + std::to_string(h.width) +
                           "x" + std::to_string(h.height) + "x" + std::to_string(bytes_per_pixel(h.pixel_format))};
  }
  return std::nullopt;
}

bool FrameDecoder::valid_header_at(std::size_t pos) const {
  const std::optional<FrameHeader> h = decode_header(buffer_.data() + pos);
  return h && !check_header(*h, 0);
}

// A complete, valid header inside the payload means the sender abandoned this frame.
bool FrameDecoder::check_truncation(const FrameHeader& h) {
  const std::size_t payload = read_ + kFrameHeaderBytes;
  if (buffer_.size() < payload + kFrameHeaderBytes) return false;
  const std::size_t last = buffer_.size() - kFrameHeaderBytes;  // last start with a whole header
  for (std::size_t pos = std::max(payload, read_ + scanned_to_); pos <= last; ++pos) {
    pos = find_magic(pos, last + 4);
    if (pos > last) break;
    if (!valid_header_at(pos)) continue;
    const std::size_t got = pos - payload;
    stats_.bytes_skipped += pos - read_;
    emit_error({DecodeError::Kind::truncated, base_offset_ + read_, pos - read_,
                "frame " + std::to_string(h.sequence) + " cut short after " + std::to_string(got) + " of " +
                    std::to_string(h.payload_bytes) + " payload bytes"});
    read_ = pos;
    scanned_to_ = 0;
    return true;
  }
  scanned_to_ = last + 1 - read_;
  return false;
}

// First "PCLE" starting in [from, end - 4], or `end` if none (memmem: a fast two-way search,
// where scanning byte by byte for 'P' would stop at every mono8 pixel of value 80).
std::size_t FrameDecoder::find_magic(std::size_t from, std::size_t end) const {
  if (end < from + 4) return end;
  const void* hit = memmem(buffer_.data() + from, end - from, kFrameMagic, 4);
  return hit == nullptr ? end : static_cast<std::size_t>(static_cast<const std::uint8_t*>(hit) - buffer_.data());
}

void FrameDecoder::start_resync(DecodeError error) {
  resync_error_ = std::move(error);
  ++read_;
  resync_error_->skipped_bytes = 1;
  ++stats_.bytes_skipped;
  scanned_to_ = 0;
}

// Looks for the next magic; keeps the last 3 bytes, which may be the start of one.
bool FrameDecoder::continue_resync() {
  const std::size_t hit = find_magic(read_, buffer_.size());
  const bool found = hit < buffer_.size();
  const std::size_t next = found ? hit : std::max(read_, buffer_.size() - std::min<std::size_t>(3, buffer_.size()));
  resync_error_->skipped_bytes += next - read_;
  stats_.bytes_skipped += next - read_;
  read_ = next;
  if (!found) return false;
  emit_error(std::move(*resync_error_));
  resync_error_.reset();
  return true;
}

void FrameDecoder::emit_error(DecodeError error) {
  ++stats_.errors;
  items_.push_back({std::nullopt, std::move(error)});
}

void FrameDecoder::compact() {
  if (read_ < kCompactThreshold || read_ * 2 < buffer_.size()) return;
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(read_));
  base_offset_ += read_;
  read_ = 0;
}

}  // namespace endoscan::pcle
