#pragma once
/// @file mcap_records.hpp
/// The MCAP records a ROS 2 recording is made of, as the writer takes them and the reader
/// returns them (https://mcap.dev/spec; the ROS 2 profile: https://mcap.dev/spec/registry).

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

namespace endoscan::bag {

/// The 8 bytes that open and close every MCAP file.
inline constexpr char kMcapMagic[] = "\x89MCAP0\r\n";
inline constexpr std::size_t kMcapMagicSize = 8;

/// Record opcodes of the MCAP specification.
enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// A message type: for ROS 2, name "pkg/msg/Type", encoding "ros2msg" and the definition text.
struct McapSchema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::string data;
};

/// A topic: for ROS 2, the ROS name, message encoding "cdr" and `offered_qos_profiles`.
struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
  std::map<std::string, std::string> metadata;
};

/// One message as read: `data` points into the reader's buffer and is valid only during the
/// callback that receives it.
struct McapMessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;      ///< when the recorder received it
  std::uint64_t publish_time_ns = 0;  ///< when its writer sent it
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

/// The Statistics record: counts and the time span of the whole file.
struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

}  // namespace endoscan::bag
