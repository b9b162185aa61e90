#pragma once
/// @file bag_info.hpp
/// What `endoscan bag info` prints and `endoscan bag recover` does, without DDS.

#include "endoscan/bag/mcap_writer.hpp"
#include "endoscan/core/status.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace endoscan::bag {

/// One topic of a recording.
struct TopicSummary {
  std::string topic;
  std::string type;           ///< the schema name ("pkg/msg/Type")
  std::string serialization;  ///< the message encoding ("cdr")
  std::uint64_t count = 0;
  std::uint64_t first_ns = 0, last_ns = 0;  ///< log times
  /// Messages per second between the first and the last (0 with fewer than two).
  double rate_hz() const;
};

/// A recording as `ros2 bag info` describes it, plus rates and how the file ended.
struct BagSummary {
  std::string path;
  std::uint64_t size_bytes = 0;
  std::string profile, library;
  std::uint64_t message_count = 0;
  std::uint64_t start_ns = 0, end_ns = 0;
  std::uint64_t chunks = 0;
  std::vector<TopicSummary> topics;  ///< sorted by topic name
  bool complete = false;     ///< the file has its summary (the recorder closed it)
  std::string damage;        ///< for an incomplete file: where and why it stops
};

/// Reads the whole file (every chunk, so rates are exact and a damaged file is described as
/// far as it goes). An error only when nothing is readable (not MCAP, no header); a file cut
/// off after its header gives complete = false and `damage`.
core::Status summarize_bag(const std::string& path, BagSummary* out);

/// The summary as text laid out like `ros2 bag info`, with a Rate column.
std::string format_bag_summary(const BagSummary& summary);

/// What recover_bag() kept.
struct RecoverReport {
  std::uint64_t messages = 0;
  std::uint64_t channels = 0;
  std::uint64_t kept_bytes = 0;   ///< of the input: its complete records
  std::uint64_t input_bytes = 0;
  std::string stopped_because;    ///< empty when the input was whole
};

/// Copies every message of every complete, valid chunk of `input` (a recording that was
/// killed, or whose disk filled up) into a new, complete file `output` with a summary.
/// `output` must differ from `input`; it is written to "<output>.part" and renamed only
/// when complete, so a failure never leaves a half-written output under its name.
core::Status recover_bag(const std::string& input, const std::string& output,
                         const McapWriterOptions& options, RecoverReport* report);

}  // namespace endoscan::bag
