#pragma once
/// @file mcap_writer.hpp
/// Writes MCAP files the way rosbag2's MCAP storage does: chunked, indexed, with a summary.

#include "endoscan/bag/mcap_records.hpp"
#include "endoscan/core/status.hpp"

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace endoscan::bag {

/// How chunks are compressed.
enum class ChunkCompression { kNone, kLz4, kZstd };

/// The MCAP name of a compression ("", "lz4", "zstd"), and back ("none" also reads as none).
const char* mcap_name(ChunkCompression compression);
bool parse_compression(const std::string& text, ChunkCompression* out);

/// Writer settings; the defaults suit a recording of the whole system.
struct McapWriterOptions {
  /// Header profile; "ros2" is what `ros2 bag`, Foxglove and Lichtblick look for.
  std::string profile = "ros2";
  /// Header library field: who wrote the file.
  std::string library = "endoscan";
  /// zstd compresses camera images about 2x at ~300 MB/s per core at level 1; lz4 is
  /// faster and weaker.
  ChunkCompression compression = ChunkCompression::kZstd;
  int zstd_level = 1;
  /// A chunk is written out once its records reach this size...
  std::size_t chunk_size_bytes = 4U << 20U;
  /// ...or once its first message is this old, so that a killed recorder loses at most the
  /// last second (the chunk still in memory). 0 = by size only.
  std::int64_t chunk_max_duration_ns = 1'000'000'000;
};

/// Writes one MCAP file: Header; then Schema and Channel records as they are added, and
/// Chunks of Messages, each followed by its MessageIndex records; on close() DataEnd, the
/// summary (schemas, channels, Statistics, ChunkIndexes), the SummaryOffsets, the Footer
/// and the closing magic. Each chunk goes to the file (the kernel) as soon as it is
/// complete, so everything but the chunk being filled survives a SIGKILL; `endoscan bag
/// recover` then rebuilds the summary. Not thread-safe: one thread writes. After a failed
/// write (a full disk) every later call returns the same error, and close() does not add a
/// summary to a file that has a hole: the file stays readable up to the failure.
class McapWriter {
 public:
  McapWriter() = default;
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Creates (truncates) `path` and writes the magic and the Header.
  core::Status open(const std::string& path, const McapWriterOptions& options = {});
  /// Adds a schema; ids start at 1 (0 means "no schema" in MCAP).
  core::Status add_schema(const std::string& name, const std::string& encoding,
                          const std::string& data, std::uint16_t* id);
  /// Adds a channel on `schema_id`; ids start at 0.
  core::Status add_channel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata, std::uint16_t* id);
  /// Adds a message to the current chunk (its sequence number counts per channel), and writes
  /// the chunk out when it is full or old enough.
  core::Status write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                     std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size);
  /// Writes out the current chunk if its first message is older than the options allow at
  /// `now_ns` (a recorder calls it from a timer, for topics that went quiet).
  core::Status flush_if_due(std::uint64_t now_ns);
  /// Writes out the current chunk now.
  core::Status flush_chunk();
  /// Writes the last chunk, the summary and the footer, and closes the file.
  core::Status close();

  bool is_open() const { return fd_ >= 0; }
  const McapStatistics& statistics() const { return statistics_; }
  /// Bytes written to the file so far.
  std::uint64_t bytes_written() const { return file_offset_; }

 private:
  struct ChunkIndexEntry {
    std::uint64_t start_ns, end_ns, offset, length, compressed_size, uncompressed_size;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
    std::uint64_t message_index_length;
  };
  core::Status write_bytes(const std::vector<std::uint8_t>& bytes);
  core::Status write_record(Opcode opcode, const std::vector<std::uint8_t>& content);
  core::Status write_summary();
  std::vector<std::uint8_t> message_index_records(std::map<std::uint16_t, std::uint64_t>* offsets);
  void reset_chunk();

  McapWriterOptions options_;
  std::string path_;
  int fd_ = -1;
  core::Status failure_;
  std::uint64_t file_offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::vector<McapSchema> schemas_;
  std::vector<McapChannel> channels_;
  std::map<std::uint16_t, std::uint32_t> next_sequence_;
  McapStatistics statistics_;
  std::vector<ChunkIndexEntry> chunk_indexes_;
  // The chunk being filled: its records, and per channel (log time, offset in records).
  std::vector<std::uint8_t> chunk_records_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::uint64_t chunk_start_ns_ = 0;
  std::uint64_t chunk_end_ns_ = 0;
  std::uint64_t chunk_opened_ns_ = 0;  ///< log time of its first message
};

}  // namespace endoscan::bag
