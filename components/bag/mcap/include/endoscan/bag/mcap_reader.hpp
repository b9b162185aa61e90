#pragma once
/// @file mcap_reader.hpp
/// Reads MCAP files: whole ones through their summary, and cut-off ones record by record.

#include "endoscan/bag/mcap_records.hpp"
#include "endoscan/core/status.hpp"

#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::bag {

/// What a pass over the data section found besides the messages.
struct McapReadReport {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  /// Bytes of the file that held complete, valid records (where a cut-off file ends).
  std::uint64_t valid_bytes = 0;
  bool reached_data_end = false;  ///< the DataEnd record was there: the file ended cleanly
};

/// A read-only MCAP file. open() checks the magic and the Header and, when the file ends with
/// a Footer and magic, loads the summary (schemas, channels, Statistics). read_messages()
/// walks the data section from the start, so it also reads a file whose recorder was killed:
/// it delivers every message of every complete, CRC-valid chunk, then returns an error that
/// says where and why the file stops. Nothing is read outside the file, a length that runs
/// past its end is an error, and no allocation is larger than the file or a chunk's
/// (bounded) uncompressed size. Schemas and channels met in the data section are added as
/// they come, so messages can be decoded without a summary.
class McapReader {
 public:
  /// The callback returns false to stop early (not an error).
  using MessageCallback = std::function<bool(const McapMessageView&)>;

  core::Status open(const std::string& path);

  const std::string& path() const { return path_; }
  const std::string& profile() const { return profile_; }
  const std::string& library() const { return library_; }
  std::uint64_t file_size() const { return file_size_; }
  /// The Statistics record of the summary; nullopt when the file has none (cut off).
  const std::optional<McapStatistics>& statistics() const { return statistics_; }
  const std::map<std::uint16_t, McapSchema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, McapChannel>& channels() const { return channels_; }
  /// The schema of a channel; nullptr for schema id 0 or an unknown one.
  const McapSchema* schema_of(const McapChannel& channel) const;

  /// Delivers every message in file order (within a chunk, in its record order).
  core::Status read_messages(const MessageCallback& on_message, McapReadReport* report = nullptr);

 private:
  core::Status read_summary();
  core::Status read_record(std::uint8_t* opcode, std::vector<std::uint8_t>* content);
  core::Status handle_record(std::uint8_t opcode, const std::vector<std::uint8_t>& content,
                             const MessageCallback& on_message, McapReadReport* report, bool* stop);
  core::Status read_chunk(const std::vector<std::uint8_t>& content, const MessageCallback& on_message,
                          McapReadReport* report, bool* stop);
  core::Status handle_inner(std::uint8_t opcode, const std::uint8_t* data, std::size_t size,
                            const MessageCallback& on_message, McapReadReport* report, bool* stop);
  core::Status error_at(std::uint64_t offset, const std::string& what) const;

  std::string path_;
  std::ifstream file_;
  std::uint64_t file_size_ = 0;
  std::uint64_t data_start_ = 0;  ///< offset of the first record after the Header
  std::string profile_, library_;
  std::optional<McapStatistics> statistics_;
  std::map<std::uint16_t, McapSchema> schemas_;
  std::map<std::uint16_t, McapChannel> channels_;
  std::vector<std::uint8_t> chunk_buffer_;
};

}  // namespace endoscan::bag
