#include "endoscan/bag/mcap_writer.hpp"

#include "byte_io.hpp"
#include "compression.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>

namespace endoscan::bag {
namespace {

using detail::ByteWriter;

// Opcode (1) + record length (8).
constexpr std::size_t kRecordPrefixBytes = 9;

void begin_record(ByteWriter& out, Opcode opcode, std::size_t* length_at) {
  out.u8(static_cast<std::uint8_t>(opcode));
  *length_at = out.size();
  out.u64(0);
}

void end_record(ByteWriter& out, std::size_t length_at) {
  out.patch_u64(length_at, out.size() - length_at - 8);
}

std::vector<std::uint8_t> schema_content(const McapSchema& schema) {
  std::vector<std::uint8_t> content;
  ByteWriter out(&content);
  out.u16(schema.id);
  out.string(schema.name);
  out.string(schema.encoding);
  out.string(schema.data);
  return content;
}

std::vector<std::uint8_t> channel_content(const McapChannel& channel) {
  std::vector<std::uint8_t> content;
  ByteWriter out(&content);
  out.u16(channel.id);
  out.u16(channel.schema_id);
  out.string(channel.topic);
  out.string(channel.message_encoding);
  out.string_map(channel.metadata);
  return content;
}

std::vector<std::uint8_t> statistics_content(const McapStatistics& stats) {
  std::vector<std::uint8_t> content;
  ByteWriter out(&content);
  out.u64(stats.message_count);
  out.u16(stats.schema_count);
  out.u32(stats.channel_count);
  out.u32(stats.attachment_count);
  out.u32(stats.metadata_count);
  out.u32(stats.chunk_count);
  out.u64(stats.message_start_time_ns);
  out.u64(stats.message_end_time_ns);
  out.u32(static_cast<std::uint32_t>(stats.channel_message_counts.size() * 10));
  for (const auto& [channel, count] : stats.channel_message_counts) {
    out.u16(channel);
    out.u64(count);
  }
  return content;
}

}  // namespace

const char* mcap_name(ChunkCompression compression) {
  switch (compression) {
    case ChunkCompression::kLz4: return "lz4";
    case ChunkCompression::kZstd: return "zstd";
    case ChunkCompression::kNone: break;
  }
  return "";
}

bool parse_compression(const std::string& text, ChunkCompression* out) {
  if (text == "zstd") *out = ChunkCompression::kZstd;
  else if (text == "lz4") *out = ChunkCompression::kLz4;
  else if (text == "none" || text.empty()) *out = ChunkCompression::kNone;
  else return false;
  return true;
}

McapWriter::~McapWriter() {
  if (is_open()) (void)close();
}

core::Status McapWriter::open(const std::string& path, const McapWriterOptions& options) {
  if (is_open()) return core::Status::error("the writer already has " + path_ + " open");
  options_ = options;
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    return core::Status::error("cannot create " + path + ": " + std::strerror(errno));
  }
  failure_ = core::Status::ok();
  std::vector<std::uint8_t> magic(kMcapMagic, kMcapMagic + kMcapMagicSize);
  if (core::Status status = write_bytes(magic); !status) return status;
  std::vector<std::uint8_t> header;
  ByteWriter out(&header);
  out.string(options_.profile);
  out.string(options_.library);
  return write_record(Opcode::kHeader, header);
}

core::Status McapWriter::write_bytes(const std::vector<std::uint8_t>& bytes) {
  if (!failure_) return failure_;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      failure_ = core::Status::error("writing " + path_ + " failed after " +
                                     std::to_string(file_offset_ + done) + " bytes: " +
                                     std::strerror(n < 0 ? errno : ENOSPC) +
                                     "; the file is readable up to there (endoscan bag recover)");
      return failure_;
    }
    done += static_cast<std::size_t>(n);
  }
  data_crc_ = detail::crc32_update(data_crc_, bytes.data(), bytes.size());
  file_offset_ += bytes.size();
  return core::Status::ok();
}

core::Status McapWriter::write_record(Opcode opcode, const std::vector<std::uint8_t>& content) {
  std::vector<std::uint8_t> record;
  record.reserve(content.size() + kRecordPrefixBytes);
  ByteWriter(&record).record(static_cast<std::uint8_t>(opcode), content);
  return write_bytes(record);
}

core::Status McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                    const std::string& data, std::uint16_t* id) {
  if (!is_open()) return core::Status::error("add_schema: no file is open");
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max() - 1) {
    return core::Status::error("too many schemas for one MCAP file");
  }
  McapSchema schema{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  if (core::Status status = write_record(Opcode::kSchema, schema_content(schema)); !status) {
    return status;
  }
  *id = schema.id;
  schemas_.push_back(std::move(schema));
  statistics_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return core::Status::ok();
}

core::Status McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const std::map<std::string, std::string>& metadata,
                                     std::uint16_t* id) {
  if (!is_open()) return core::Status::error("add_channel: no file is open");
  if (schema_id > schemas_.size()) {
    return core::Status::error("add_channel " + topic + ": unknown schema " + std::to_string(schema_id));
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    return core::Status::error("too many channels for one MCAP file");
  }
  McapChannel channel{static_cast<std::uint16_t>(channels_.size()), schema_id, topic,
                      message_encoding, metadata};
  if (core::Status status = write_record(Opcode::kChannel, channel_content(channel)); !status) {
    return status;
  }
  *id = channel.id;
  channels_.push_back(std::move(channel));
  statistics_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return core::Status::ok();
}

core::Status McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                               std::uint64_t publish_time_ns, const std::uint8_t* data,
                               std::size_t size) {
  if (!is_open()) return core::Status::error("write: no file is open");
  if (!failure_) return failure_;
  if (channel_id >= channels_.size()) {
    return core::Status::error("write: unknown channel " + std::to_string(channel_id));
  }
  if (chunk_records_.empty()) {
    chunk_start_ns_ = chunk_end_ns_ = chunk_opened_ns_ = log_time_ns;
  }
  chunk_index_[channel_id].emplace_back(log_time_ns, chunk_records_.size());
  ByteWriter out(&chunk_records_);
  std::size_t length_at = 0;
  begin_record(out, Opcode::kMessage, &length_at);
  out.u16(channel_id);
  out.u32(next_sequence_[channel_id]++);
  out.u64(log_time_ns);
  out.u64(publish_time_ns);
  out.bytes(data, size);
  end_record(out, length_at);

  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  if (statistics_.message_count == 0) {
    statistics_.message_start_time_ns = statistics_.message_end_time_ns = log_time_ns;
  }
  statistics_.message_start_time_ns = std::min(statistics_.message_start_time_ns, log_time_ns);
  statistics_.message_end_time_ns = std::max(statistics_.message_end_time_ns, log_time_ns);
  ++statistics_.message_count;
  ++statistics_.channel_message_counts[channel_id];

  if (chunk_records_.size() >= options_.chunk_size_bytes) return flush_chunk();
  return flush_if_due(log_time_ns);
}

core::Status McapWriter::flush_if_due(std::uint64_t now_ns) {
  if (chunk_records_.empty() || options_.chunk_max_duration_ns <= 0) return core::Status::ok();
  if (now_ns < chunk_opened_ns_ + static_cast<std::uint64_t>(options_.chunk_max_duration_ns)) {
    return core::Status::ok();
  }
  return flush_chunk();
}

std::vector<std::uint8_t> McapWriter::message_index_records(
    std::map<std::uint16_t, std::uint64_t>* offsets) {
  std::vector<std::uint8_t> records;
  ByteWriter out(&records);
  for (const auto& [channel, entries] : chunk_index_) {
    (*offsets)[channel] = file_offset_ + records.size();
    std::size_t length_at = 0;
    begin_record(out, Opcode::kMessageIndex, &length_at);
    out.u16(channel);
    out.u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time_ns, offset] : entries) {
      out.u64(time_ns);
      out.u64(offset);
    }
    end_record(out, length_at);
  }
  return records;
}

core::Status McapWriter::flush_chunk() {
  if (!failure_) return failure_;
  if (chunk_records_.empty()) return core::Status::ok();
  const char* compression = mcap_name(options_.compression);
  std::vector<std::uint8_t> compressed;
  if (core::Status status = detail::compress(compression, options_.zstd_level, chunk_records_, &compressed);
      !status) {
    return status;
  }
  std::vector<std::uint8_t> chunk;
  chunk.reserve(compressed.size() + 64);
  ByteWriter out(&chunk);
  std::size_t length_at = 0;
  begin_record(out, Opcode::kChunk, &length_at);
  out.u64(chunk_start_ns_);
  out.u64(chunk_end_ns_);
  out.u64(chunk_records_.size());
  out.u32(detail::crc32_update(0, chunk_records_.data(), chunk_records_.size()));
  out.string(compression);
  out.u64(compressed.size());
  out.bytes(compressed.data(), compressed.size());
  end_record(out, length_at);

  ChunkIndexEntry entry{chunk_start_ns_, chunk_end_ns_, file_offset_, chunk.size(),
                        compressed.size(), chunk_records_.size(), {}, 0};
  if (core::Status status = write_bytes(chunk); !status) return status;
  const std::vector<std::uint8_t> indexes = message_index_records(&entry.message_index_offsets);
  entry.message_index_length = indexes.size();
  if (core::Status status = write_bytes(indexes); !status) return status;
  chunk_indexes_.push_back(std::move(entry));
  statistics_.chunk_count = static_cast<std::uint32_t>(chunk_indexes_.size());
  reset_chunk();
  return core::Status::ok();
}

void McapWriter::reset_chunk() {
  chunk_records_.clear();
  chunk_index_.clear();
}

core::Status McapWriter::write_summary() {
  const std::uint64_t summary_start = file_offset_;
  std::vector<std::uint8_t> summary;
  ByteWriter out(&summary);
  struct Group {
    Opcode opcode;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Opcode opcode, auto&& write_group) {
    const std::size_t begin = summary.size();
    write_group();
    if (summary.size() > begin) groups.push_back({opcode, summary_start + begin, summary.size() - begin});
  };
  auto record = [&](Opcode opcode, const std::vector<std::uint8_t>& content) {
    out.record(static_cast<std::uint8_t>(opcode), content);
  };
  group(Opcode::kSchema, [&] { for (const auto& s : schemas_) record(Opcode::kSchema, schema_content(s)); });
  group(Opcode::kChannel, [&] { for (const auto& c : channels_) record(Opcode::kChannel, channel_content(c)); });
  group(Opcode::kStatistics, [&] { record(Opcode::kStatistics, statistics_content(statistics_)); });
  group(Opcode::kChunkIndex, [&] {
    for (const auto& chunk : chunk_indexes_) {
      std::vector<std::uint8_t> content;
      ByteWriter index(&content);
      index.u64(chunk.start_ns);
      index.u64(chunk.end_ns);
      index.u64(chunk.offset);
      index.u64(chunk.length);
      index.u32(static_cast<std::uint32_t>(chunk.message_index_offsets.size() * 10));
      for (const auto& [channel, offset] : chunk.message_index_offsets) {
        index.u16(channel);
        index.u64(offset);
      }
      index.u64(chunk.message_index_length);
      index.string(mcap_name(options_.compression));
      index.u64(chunk.compressed_size);
      index.u64(chunk.uncompressed_size);
      record(Opcode::kChunkIndex, content);
    }
  });
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const Group& g : groups) {
    std::vector<std::uint8_t> content;
    ByteWriter offset(&content);
    offset.u8(static_cast<std::uint8_t>(g.opcode));
    offset.u64(g.start);
    offset.u64(g.length);
    record(Opcode::kSummaryOffset, content);
  }
  // The footer's CRC covers the summary and the footer up to the CRC field itself.
  out.u8(static_cast<std::uint8_t>(Opcode::kFooter));
  out.u64(20);
  out.u64(summary_start);
  out.u64(summary_offset_start);
  out.u32(detail::crc32_update(0, summary.data(), summary.size()));
  out.bytes(reinterpret_cast<const std::uint8_t*>(kMcapMagic), kMcapMagicSize);
  return write_bytes(summary);
}

core::Status McapWriter::close() {
  if (!is_open()) return core::Status::ok();
  core::Status status = flush_chunk();
  if (status) {
    std::vector<std::uint8_t> data_end;
    ByteWriter(&data_end).u32(data_crc_);
    status = write_record(Opcode::kDataEnd, data_end);
  }
  if (status) status = write_summary();
  if (::close(fd_) != 0 && status) {
    status = core::Status::error("closing " + path_ + " failed: " + std::strerror(errno));
  }
  fd_ = -1;
  return status;
}

}  // namespace endoscan::bag
