#include "endoscan/bag/mcap_reader.hpp"

#include "byte_io.hpp"
#include "compression.hpp"

#include <cstring>

namespace endoscan::bag {
namespace {

using detail::ByteReader;

constexpr std::size_t kRecordPrefixBytes = 9;
constexpr std::size_t kFooterRecordBytes = kRecordPrefixBytes + 20;
constexpr std::size_t kMessageFixedBytes = 2 + 4 + 8 + 8;

bool parse_schema(ByteReader& in, McapSchema* schema) {
  schema->id = in.u16();
  schema->name = in.string();
  schema->encoding = in.string();
  schema->data = std::string(in.prefixed_bytes32());
  return in.ok();
}

bool parse_channel(ByteReader& in, McapChannel* channel) {
  channel->id = in.u16();
  channel->schema_id = in.u16();
  channel->topic = in.string();
  channel->message_encoding = in.string();
  channel->metadata = in.string_map();
  return in.ok();
}

bool parse_statistics(ByteReader& in, McapStatistics* stats) {
  stats->message_count = in.u64();
  stats->schema_count = in.u16();
  stats->channel_count = in.u32();
  stats->attachment_count = in.u32();
  stats->metadata_count = in.u32();
  stats->chunk_count = in.u32();
  stats->message_start_time_ns = in.u64();
  stats->message_end_time_ns = in.u64();
  const std::string_view counts = in.prefixed_bytes32();
  ByteReader entries(reinterpret_cast<const std::uint8_t*>(counts.data()), counts.size());
  while (entries.ok() && entries.remaining() > 0) {
    const std::uint16_t channel = entries.u16();
    const std::uint64_t count = entries.u64();
    if (entries.ok()) stats->channel_message_counts[channel] = count;
  }
  return in.ok() && entries.ok();
}

std::string opcode_name(std::uint8_t opcode) {
  static const char* const kNames[] = {"?", "Header", "Footer", "Schema", "Channel", "Message",
                                       "Chunk", "MessageIndex", "ChunkIndex", "Attachment",
                                       "AttachmentIndex", "Statistics", "Metadata",
                                       "MetadataIndex", "SummaryOffset", "DataEnd"};
  if (opcode >= 1 && opcode <= 0x0F) return kNames[opcode];
  return "unknown (0x" + std::to_string(opcode) + ")";
}

}  // namespace

core::Status McapReader::error_at(std::uint64_t offset, const std::string& what) const {
  return core::Status::error(path_ + ": " + what + " at byte " + std::to_string(offset) + " of " +
                             std::to_string(file_size_));
}

core::Status McapReader::open(const std::string& path) {
  path_ = path;
  file_.open(path, std::ios::binary);
  if (!file_) return core::Status::error("cannot open " + path + ": " + std::strerror(errno));
  file_.seekg(0, std::ios::end);
  file_size_ = static_cast<std::uint64_t>(file_.tellg());
  file_.seekg(0);
  char magic[kMcapMagicSize] = {};
  file_.read(magic, kMcapMagicSize);
  if (!file_ || std::memcmp(magic, kMcapMagic, kMcapMagicSize) != 0) {
    return core::Status::error(path + " is not an MCAP file (it does not start with the MCAP magic)");
  }
  std::uint8_t opcode = 0;
  std::vector<std::uint8_t> content;
  if (core::Status status = read_record(&opcode, &content); !status) return status;
  if (opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
    return error_at(kMcapMagicSize, "expected the Header record, found " + opcode_name(opcode));
  }
  ByteReader header(content.data(), content.size());
  profile_ = header.string();
  library_ = header.string();
  if (!header.ok()) return error_at(kMcapMagicSize, "malformed Header record");
  data_start_ = static_cast<std::uint64_t>(file_.tellg());
  return read_summary();
}

core::Status McapReader::read_record(std::uint8_t* opcode, std::vector<std::uint8_t>* content) {
  const auto offset = static_cast<std::uint64_t>(file_.tellg());
  if (file_size_ - offset < kRecordPrefixBytes) {
    return error_at(offset, "the file ends inside a record's header (cut off)");
  }
  std::uint8_t prefix[kRecordPrefixBytes];
  file_.read(reinterpret_cast<char*>(prefix), kRecordPrefixBytes);
  ByteReader in(prefix, kRecordPrefixBytes);
  *opcode = in.u8();
  const std::uint64_t length = in.u64();
  if (length > file_size_ - offset - kRecordPrefixBytes) {
    return error_at(offset, "a " + opcode_name(*opcode) + " record of " + std::to_string(length) +
                                " bytes runs past the end of the file (cut off)");
  }
  content->resize(static_cast<std::size_t>(length));
  file_.read(reinterpret_cast<char*>(content->data()), static_cast<std::streamsize>(length));
  if (!file_) return error_at(offset, "read error");
  return core::Status::ok();
}

// A whole file ends with Footer + magic; its summary holds the schemas, channels and
// Statistics. A file without them (a killed recorder) is read from its data section alone.
core::Status McapReader::read_summary() {
  if (file_size_ < data_start_ + kFooterRecordBytes + kMcapMagicSize) return core::Status::ok();
  const std::uint64_t footer_at = file_size_ - kMcapMagicSize - kFooterRecordBytes;
  std::vector<std::uint8_t> tail(kFooterRecordBytes + kMcapMagicSize);
  file_.seekg(static_cast<std::streamoff>(footer_at));
  file_.read(reinterpret_cast<char*>(tail.data()), static_cast<std::streamsize>(tail.size()));
  if (!file_ || std::memcmp(tail.data() + kFooterRecordBytes, kMcapMagic, kMcapMagicSize) != 0 ||
      tail[0] != static_cast<std::uint8_t>(Opcode::kFooter)) {
    file_.clear();
    file_.seekg(static_cast<std::streamoff>(data_start_));
    return core::Status::ok();
  }
  ByteReader footer(tail.data() + kRecordPrefixBytes, 20);
  const std::uint64_t summary_start = footer.u64();
  (void)footer.u64();
  const std::uint32_t summary_crc = footer.u32();
  if (summary_start == 0) {
    file_.seekg(static_cast<std::streamoff>(data_start_));
    return core::Status::ok();
  }
  if (summary_start < data_start_ || summary_start > footer_at) {
    return error_at(footer_at, "the Footer points its summary outside the file");
  }
  std::vector<std::uint8_t> summary(static_cast<std::size_t>(footer_at - summary_start));
  file_.seekg(static_cast<std::streamoff>(summary_start));
  file_.read(reinterpret_cast<char*>(summary.data()), static_cast<std::streamsize>(summary.size()));
  if (summary_crc != 0) {
    std::uint32_t crc = detail::crc32_update(0, summary.data(), summary.size());
    crc = detail::crc32_update(crc, tail.data(), kRecordPrefixBytes + 16);
    if (crc != summary_crc) return error_at(summary_start, "the summary's CRC does not match");
  }
  ByteReader in(summary.data(), summary.size());
  while (in.ok() && in.remaining() > 0) {
    const std::uint8_t opcode = in.u8();
    const std::string_view body = in.take(in.u64());
    ByteReader record(reinterpret_cast<const std::uint8_t*>(body.data()), body.size());
    if (opcode == static_cast<std::uint8_t>(Opcode::kSchema)) {
      McapSchema schema;
      if (parse_schema(record, &schema)) schemas_[schema.id] = schema;
    } else if (opcode == static_cast<std::uint8_t>(Opcode::kChannel)) {
      McapChannel channel;
      if (parse_channel(record, &channel)) channels_[channel.id] = channel;
    } else if (opcode == static_cast<std::uint8_t>(Opcode::kStatistics)) {
      McapStatistics stats;
      if (parse_statistics(record, &stats)) statistics_ = stats;
    }
  }
  if (!in.ok()) return error_at(summary_start, "malformed summary section");
  file_.seekg(static_cast<std::streamoff>(data_start_));
  return core::Status::ok();
}

const McapSchema* McapReader::schema_of(const McapChannel& channel) const {
  const auto it = schemas_.find(channel.schema_id);
  return it == schemas_.end() ? nullptr : &it->second;
}

core::Status McapReader::read_messages(const MessageCallback& on_message, McapReadReport* report) {
  McapReadReport local;
  if (report == nullptr) report = &local;
  *report = McapReadReport{};
  file_.clear();
  file_.seekg(static_cast<std::streamoff>(data_start_));
  report->valid_bytes = data_start_;
  std::vector<std::uint8_t> content;
  bool stop = false;
  while (!stop && !report->reached_data_end) {
    const auto offset = static_cast<std::uint64_t>(file_.tellg());
    if (offset == file_size_) return error_at(offset, "the file ends without a DataEnd record (cut off)");
    std::uint8_t opcode = 0;
    if (core::Status status = read_record(&opcode, &content); !status) return status;
    if (core::Status status = handle_record(opcode, content, on_message, report, &stop); !status) {
      return error_at(offset, status.message());
    }
    report->valid_bytes = static_cast<std::uint64_t>(file_.tellg());
  }
  return core::Status::ok();
}

core::Status McapReader::handle_record(std::uint8_t opcode, const std::vector<std::uint8_t>& content,
                                       const MessageCallback& on_message, McapReadReport* report,
                                       bool* stop) {
  if (opcode == static_cast<std::uint8_t>(Opcode::kChunk)) {
    return read_chunk(content, on_message, report, stop);
  }
  if (opcode == static_cast<std::uint8_t>(Opcode::kDataEnd)) {
    report->reached_data_end = true;
    return core::Status::ok();
  }
  return handle_inner(opcode, content.data(), content.size(), on_message, report, stop);
}

core::Status McapReader::read_chunk(const std::vector<std::uint8_t>& content,
                                    const MessageCallback& on_message, McapReadReport* report,
                                    bool* stop) {
  ByteReader in(content.data(), content.size());
  (void)in.u64();
  (void)in.u64();
  const std::uint64_t uncompressed_size = in.u64();
  const std::uint32_t uncompressed_crc = in.u32();
  const std::string compression = in.string();
  const std::string_view records = in.prefixed_bytes64();
  if (!in.ok()) return core::Status::error("malformed Chunk record");
  if (core::Status status = detail::decompress(compression, records, uncompressed_size, &chunk_buffer_);
      !status) {
    return core::Status::error("damaged chunk: " + status.message());
  }
  if (uncompressed_crc != 0 &&
      detail::crc32_update(0, chunk_buffer_.data(), chunk_buffer_.size()) != uncompressed_crc) {
    return core::Status::error("damaged chunk: its CRC does not match");
  }
  ++report->chunks;
  ByteReader inner(chunk_buffer_.data(), chunk_buffer_.size());
  while (!*stop && inner.remaining() > 0) {
    const std::uint8_t opcode = inner.u8();
    const std::string_view body = inner.take(inner.u64());
    if (!inner.ok()) return core::Status::error("a record inside a chunk runs past its end");
    core::Status status = handle_inner(opcode, reinterpret_cast<const std::uint8_t*>(body.data()),
                                       body.size(), on_message, report, stop);
    if (!status) return status;
  }
  return core::Status::ok();
}

core::Status McapReader::handle_inner(std::uint8_t opcode, const std::uint8_t* data, std::size_t size,
                                      const MessageCallback& on_message, McapReadReport* report,
                                      bool* stop) {
  ByteReader in(data, size);
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kSchema: {
      McapSchema schema;
      if (!parse_schema(in, &schema)) return core::Status::error("malformed Schema record");
      schemas_[schema.id] = std::move(schema);
      return core::Status::ok();
    }
    case Opcode::kChannel: {
      McapChannel channel;
      if (!parse_channel(in, &channel)) return core::Status::error("malformed Channel record");
      channels_[channel.id] = std::move(channel);
      return core::Status::ok();
    }
    case Opcode::kMessage: {
      if (size < kMessageFixedBytes) return core::Status::error("malformed Message record");
      McapMessageView message;
      message.channel_id = in.u16();
      message.sequence = in.u32();
      message.log_time_ns = in.u64();
      message.publish_time_ns = in.u64();
      message.data = data + kMessageFixedBytes;
      message.size = size - kMessageFixedBytes;
      if (channels_.count(message.channel_id) == 0) {
        return core::Status::error("a message on channel " + std::to_string(message.channel_id) +
                                   ", which no Channel record defined before it");
      }
      ++report->messages;
      if (!on_message(message)) *stop = true;
      return core::Status::ok();
    }
    case Opcode::kHeader:
    case Opcode::kFooter:
      return core::Status::error("a " + opcode_name(opcode) + " record inside the data section");
    default:
      // Indexes, attachments, metadata and records of later versions: nothing to deliver.
      return core::Status::ok();
  }
}

}  // namespace endoscan::bag
