#include "endoscan/bag/bag_info.hpp"

#include "endoscan/bag/mcap_reader.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <sstream>

namespace endoscan::bag {
namespace {

constexpr double kNsPerS = 1e9;

std::string human_size(std::uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1024.0 && unit < 4) {
    value /= 1024.0;
    ++unit;
  }
  char text[32];
  std::snprintf(text, sizeof text, "%.1f %s", value, units[unit]);
  return text;
}

std::string wall_time(std::uint64_t time_ns) {
  const auto seconds = static_cast<std::time_t>(time_ns / 1'000'000'000ULL);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char date[64];
  std::strftime(date, sizeof date, "%b %e %Y %H:%M:%S", &utc);
  char text[128];
  std::snprintf(text, sizeof text, "%s.%03u UTC (%llu.%09llu)", date,
                static_cast<unsigned>((time_ns / 1'000'000ULL) % 1000ULL),
                static_cast<unsigned long long>(time_ns / 1'000'000'000ULL),
                static_cast<unsigned long long>(time_ns % 1'000'000'000ULL));
  return text;
}

void add_message(const McapReader& reader, const McapMessageView& message,
                 std::map<std::uint16_t, TopicSummary>* topics, BagSummary* out) {
  TopicSummary& topic = (*topics)[message.channel_id];
  if (topic.count == 0) {
    const McapChannel& channel = reader.channels().at(message.channel_id);
    const McapSchema* schema = reader.schema_of(channel);
    topic.topic = channel.topic;
    topic.type = schema != nullptr ? schema->name : "";
    topic.serialization = channel.message_encoding;
    topic.first_ns = topic.last_ns = message.log_time_ns;
  }
  ++topic.count;
  topic.first_ns = std::min(topic.first_ns, message.log_time_ns);
  topic.last_ns = std::max(topic.last_ns, message.log_time_ns);
  if (out->message_count == 0) out->start_ns = out->end_ns = message.log_time_ns;
  ++out->message_count;
  out->start_ns = std::min(out->start_ns, message.log_time_ns);
  out->end_ns = std::max(out->end_ns, message.log_time_ns);
}

}  // namespace

double TopicSummary::rate_hz() const {
  if (count < 2 || last_ns <= first_ns) return 0.0;
  return static_cast<double>(count - 1) * kNsPerS / static_cast<double>(last_ns - first_ns);
}

core::Status summarize_bag(const std::string& path, BagSummary* out) {
  *out = BagSummary{};
  out->path = path;
  McapReader reader;
  if (core::Status status = reader.open(path); !status) return status;
  out->size_bytes = reader.file_size();
  out->profile = reader.profile();
  out->library = reader.library();
  std::map<std::uint16_t, TopicSummary> topics;
  McapReadReport report;
  const core::Status read = reader.read_messages(
      [&](const McapMessageView& message) {
        add_message(reader, message, &topics, out);
        return true;
      },
      &report);
  out->chunks = report.chunks;
  out->complete = read.is_ok() && reader.statistics().has_value();
  if (!read) out->damage = read.message();
  // Channels that recorded nothing still belong in the list, as ros2 bag info shows them.
  for (const auto& [id, channel] : reader.channels()) {
    if (topics.count(id) != 0) continue;
    const McapSchema* schema = reader.schema_of(channel);
    topics[id] = TopicSummary{channel.topic, schema != nullptr ? schema->name : "",
                              channel.message_encoding, 0, 0, 0};
  }
  for (auto& [id, topic] : topics) out->topics.push_back(std::move(topic));
  std::sort(out->topics.begin(), out->topics.end(),
            [](const TopicSummary& a, const TopicSummary& b) { return a.topic < b.topic; });
  return core::Status::ok();
}

std::string format_bag_summary(const BagSummary& summary) {
  std::ostringstream text;
  char line[512];
  const double duration_s = static_cast<double>(summary.end_ns - summary.start_ns) / kNsPerS;
  text << "Files:             " << summary.path << "\n";
  text << "Bag size:          " << human_size(summary.size_bytes) << "\n";
  text << "Storage id:        mcap (profile " << summary.profile << ", written by " << summary.library << ")\n";
  std::snprintf(line, sizeof line, "Duration:          %.9fs\n", duration_s);
  text << line;
  if (summary.message_count > 0) {
    text << "Start:             " << wall_time(summary.start_ns) << "\n";
    text << "End:               " << wall_time(summary.end_ns) << "\n";
  }
  text << "Messages:          " << summary.message_count << "\n";
  text << "Chunks:            " << summary.chunks << "\n";
  text << "Topic information:";
  bool first = true;
  for (const TopicSummary& topic : summary.topics) {
    std::snprintf(line, sizeof line,
                  "%sTopic: %s | Type: %s | Count: %llu | Rate: %.2f Hz | Serialization Format: %s\n",
                  first ? " " : "                   ", topic.topic.c_str(), topic.type.c_str(),
                  static_cast<unsigned long long>(topic.count), topic.rate_hz(),
                  topic.serialization.c_str());
    text << line;
    first = false;
  }
  if (first) text << "\n";
  if (!summary.complete) {
    text << "Incomplete:        " << (summary.damage.empty() ? "no summary" : summary.damage)
         << "\n                   (the recorder did not close it; endoscan bag recover "
         << summary.path << " rewrites what is readable as a complete file)\n";
  }
  return text.str();
}

}  // namespace endoscan::bag
