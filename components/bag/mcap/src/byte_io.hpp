#pragma once
/// @file byte_io.hpp
/// Little-endian fields of MCAP records: appended to a buffer, or read back with bounds checks.

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace endoscan::bag::detail {

/// Appends MCAP's primitive fields (little-endian integers, u32-prefixed strings and byte
/// arrays, u32-byte-length-prefixed maps) to a byte buffer.
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>* out) : out_(out) {}
  void u8(std::uint8_t value) { out_->push_back(value); }
  void u16(std::uint16_t value) { little_endian(value, 2); }
  void u32(std::uint32_t value) { little_endian(value, 4); }
  void u64(std::uint64_t value) { little_endian(value, 8); }
  void string(std::string_view text);
  void bytes(const std::uint8_t* data, std::size_t size) { out_->insert(out_->end(), data, data + size); }
  void string_map(const std::map<std::string, std::string>& map);
  /// A whole record: opcode, u64 length, content.
  void record(std::uint8_t opcode, const std::vector<std::uint8_t>& content);
  /// Overwrites 8 bytes at `offset` (a record length known only after its content).
  void patch_u64(std::size_t offset, std::uint64_t value);
  std::size_t size() const { return out_->size(); }

 private:
  void little_endian(std::uint64_t value, int bytes);
  std::vector<std::uint8_t>* out_;
};

/// Reads fields from [data, data + size); once a read runs past the end every later read
/// returns zero values and ok() is false, so a parser checks once at the end of a record.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(little_endian(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(little_endian(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(little_endian(4)); }
  std::uint64_t u64() { return little_endian(8); }
  std::string string();
  /// A u32-length-prefixed byte array, as a view into the input.
  std::string_view prefixed_bytes32();
  /// A u64-length-prefixed byte array (a chunk's records), as a view into the input.
  std::string_view prefixed_bytes64();
  std::map<std::string, std::string> string_map();
  /// The rest of the input, as a view.
  std::string_view rest();
  /// Takes `count` bytes as a view; fails (empty view) if fewer are left.
  std::string_view take(std::uint64_t count);
  bool ok() const { return ok_; }
  std::size_t remaining() const { return size_ - position_; }
  std::size_t position() const { return position_; }

 private:
  std::uint64_t little_endian(int bytes);
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t position_ = 0;
  bool ok_ = true;
};

/// zlib's CRC-32 (the one MCAP uses) of `size` bytes, continuing from `crc` (0 to start).
std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size);

}  // namespace endoscan::bag::detail
