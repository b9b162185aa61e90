#include "byte_io.hpp"

#include <zlib.h>

#include <algorithm>
#include <limits>

namespace endoscan::bag::detail {

void ByteWriter::little_endian(std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) {
    out_->push_back(static_cast<std::uint8_t>(value >> (8 * i)));
  }
}

void ByteWriter::string(std::string_view text) {
  u32(static_cast<std::uint32_t>(text.size()));
  out_->insert(out_->end(), text.begin(), text.end());
}

void ByteWriter::string_map(const std::map<std::string, std::string>& map) {
  const std::size_t length_at = size();
  u32(0);
  for (const auto& [key, value] : map) {
    string(key);
    string(value);
  }
  const auto length = static_cast<std::uint32_t>(size() - length_at - 4);
  for (int i = 0; i < 4; ++i) (*out_)[length_at + i] = static_cast<std::uint8_t>(length >> (8 * i));
}

void ByteWriter::record(std::uint8_t opcode, const std::vector<std::uint8_t>& content) {
  u8(opcode);
  u64(content.size());
  bytes(content.data(), content.size());
}

void ByteWriter::patch_u64(std::size_t offset, std::uint64_t value) {
  for (int i = 0; i < 8; ++i) (*out_)[offset + i] = static_cast<std::uint8_t>(value >> (8 * i));
}

std::uint64_t ByteReader::little_endian(int bytes) {
  if (!ok_ || remaining() < static_cast<std::size_t>(bytes)) {
    ok_ = false;
    return 0;
  }
  std::uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) {
    value |= static_cast<std::uint64_t>(data_[position_ + i]) << (8 * i);
  }
  position_ += static_cast<std::size_t>(bytes);
  return value;
}

std::string_view ByteReader::take(std::uint64_t count) {
  if (!ok_ || count > remaining()) {
    ok_ = false;
    return {};
  }
  std::string_view view(reinterpret_cast<const char*>(data_ + position_), static_cast<std::size_t>(count));
  position_ += static_cast<std::size_t>(count);
  return view;
}

std::string ByteReader::string() { return std::string(prefixed_bytes32()); }

std::string_view ByteReader::prefixed_bytes32() { return take(u32()); }

std::string_view ByteReader::prefixed_bytes64() { return take(u64()); }

std::string_view ByteReader::rest() { return take(remaining()); }

std::map<std::string, std::string> ByteReader::string_map() {
  std::map<std::string, std::string> map;
  const std::string_view entries = prefixed_bytes32();
  ByteReader inner(reinterpret_cast<const std::uint8_t*>(entries.data()), entries.size());
  while (ok_ && inner.ok() && inner.remaining() > 0) {
    std::string key = inner.string();
    std::string value = inner.string();
    if (inner.ok()) map[std::move(key)] = std::move(value);
  }
  if (!inner.ok()) ok_ = false;
  return map;
}

std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size) {
  const auto* bytes = static_cast<const Bytef*>(data);
  uLong value = crc;
  while (size > 0) {
    // zlib takes a uInt length: feed huge buffers in pieces.
    const std::size_t piece = std::min<std::size_t>(size, std::numeric_limits<uInt>::max());
    value = ::crc32(value, bytes, static_cast<uInt>(piece));
    bytes += piece;
    size -= piece;
  }
  return static_cast<std::uint32_t>(value);
}

}  // namespace endoscan::bag::detail
