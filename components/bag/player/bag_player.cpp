#include "bag_player.hpp"

#include "endoscan/core/clock.hpp"
#include "endoscan/core/msg_schema.hpp"
#include "offered_qos.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <queue>

namespace endoscan::bag {
namespace {

constexpr double kNsPerS = 1e9;

std::int64_t to_ns(double seconds) { return static_cast<std::int64_t>(std::llround(seconds * kNsPerS)); }

// Why a channel cannot be played, or empty when it can: CDR with a ros2msg schema whose
// definitions parse (so any ROS 2 tool could decode what we publish).
std::string unplayable_reason(const McapReader& reader, const McapChannel& channel) {
  if (channel.message_encoding != "cdr") {
    return "message encoding '" + channel.message_encoding + "' (only ROS 2's cdr is played)";
  }
  const McapSchema* schema = reader.schema_of(channel);
  if (schema == nullptr) return "no schema: its type is unknown";
  if (schema->encoding != "ros2msg") return "schema encoding '" + schema->encoding + "', not ros2msg";
  core::MsgSchemaRegistry registry;
  if (core::Status status = registry.add_mcap_schema(schema->name, schema->data); !status) {
    return "its definition of " + schema->name + " does not parse: " + status.message();
  }
  return {};
}

}  // namespace

BagPlayer::BagPlayer(core::Node& node, PlayOptions options) : node_(node), options_(std::move(options)) {}

void BagPlayer::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
}

core::Status BagPlayer::check_options() const {
  if (!(options_.rate > 0.0) || !std::isfinite(options_.rate)) return core::Status::error("--rate must be > 0");
  if (options_.start_s < 0.0) return core::Status::error("--start must be >= 0");
  if (options_.duration_s < 0.0) return core::Status::error("--duration must be >= 0");
  if (!(options_.clock_rate_hz > 0.0)) return core::Status::error("--clock-rate-hz must be > 0");
  return core::Status::ok();
}

bool BagPlayer::selected(const std::string& topic) const {
  return options_.topics.empty() ||
         std::find(options_.topics.begin(), options_.topics.end(), topic) != options_.topics.end();
}

core::Status BagPlayer::open_channels(const McapReader& reader) {
  std::vector<std::string> refused;
  bool has_clock = false;
  for (const auto& [id, channel] : reader.channels()) {
    if (!selected(channel.topic)) continue;
    has_clock = has_clock || channel.topic == "/clock";
    if (const std::string reason = unplayable_reason(reader, channel); !reason.empty()) {
      refused.push_back(channel.topic + ": " + reason);
      continue;
    }
    std::vector<core::QosProfile> offers;
    const auto qos_yaml = channel.metadata.find("offered_qos_profiles");
    if (qos_yaml != channel.metadata.end()) {
      if (core::Status status = parse_offered_qos(qos_yaml->second, &offers); !status) {
        refused.push_back(channel.topic + ": " + status.message());
        continue;
      }
    }
    const std::string type = reader.schema_of(channel)->name;
    channels_[id] = Channel{channel.topic, node_.create_raw_publisher(channel.topic, type, playback_qos(offers))};
  }
  if (!refused.empty()) {
    std::string text = "cannot play " + reader.path() + ":";
    for (const auto& line : refused) text += "\n  " + line;
    return core::Status::error(text + "\n(leave such topics out with --topics)");
  }
  for (const std::string& topic : options_.topics) {
    const bool found = std::any_of(channels_.begin(), channels_.end(),
                                   [&](const auto& entry) { return entry.second.topic == topic; });
    if (!found) return core::Status::error(reader.path() + " has no topic " + topic + " (see endoscan bag info)");
  }
  if (options_.publish_clock && !has_clock) {
    clock_ = node_.create_publisher<rosgraph_msgs::msg::Clock>("/clock",
                                                              core::QosProfile::sensor_data().with_depth(1));
  }
  return core::Status::ok();
}

core::Status BagPlayer::play(const std::string& path, PlayReport* report) {
  *report = PlayReport{};
  if (core::Status status = check_options(); !status) return status;
  McapReader reader;
  if (core::Status status = reader.open(path); !status) return status;
  if (core::Status status = open_channels(reader); !status) return status;
  if (channels_.empty()) return core::Status::error(path + " has no topics to play");
  node_.log().info("playing {} topics of {} at {}x{}", channels_.size(), path, options_.rate,
                   options_.loop ? ", looping" : "");
  if (!wait_until(core::steady_ns() + to_ns(options_.delay_s))) {
    report->stopped = true;
    return core::Status::ok();
  }
  do {
    steady_origin_ns_ = 0;
    clock_last_ns_ = 0;  // a loop starts the clock again, as ros2 bag play --loop
    if (core::Status status = play_once(path, report); !status) return status;
  } while (options_.loop && !stop_);
  report->stopped = stop_;
  return core::Status::ok();
}

core::Status BagPlayer::play_once(const std::string& path, PlayReport* report) {
  McapReader reader;
  if (core::Status status = reader.open(path); !status) return status;
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> window;
  const std::uint64_t window_ns = static_cast<std::uint64_t>(to_ns(options_.reorder_window_s));
  std::uint64_t begin_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint64_t newest_ns = 0;
  std::uint64_t order = 0;
  std::uint64_t first_played_ns = 0;
  std::uint64_t last_played_ns = 0;
  auto emit = [&](const Pending& message) {
    if (first_played_ns == 0) first_played_ns = message.log_time_ns;
    last_played_ns = message.log_time_ns;
    publish(message, report);
  };
  const core::Status read = reader.read_messages([&](const McapMessageView& m) {
    if (channels_.count(m.channel_id) == 0) return !stop_;
    if (begin_ns == 0) {
      const std::uint64_t first = reader.statistics() ? reader.statistics()->message_start_time_ns : m.log_time_ns;
      begin_ns = first + static_cast<std::uint64_t>(to_ns(options_.start_s));
      end_ns = options_.duration_s > 0.0 ? begin_ns + static_cast<std::uint64_t>(to_ns(options_.duration_s)) : 0;
    }
    if (end_ns != 0 && m.log_time_ns > end_ns + window_ns) return false;
    if (m.log_time_ns < begin_ns || (end_ns != 0 && m.log_time_ns > end_ns)) return !stop_;
    window.push(Pending{m.log_time_ns, order++, m.channel_id, core::RawMessage{{m.data, m.data + m.size}}});
    newest_ns = std::max(newest_ns, m.log_time_ns);
    while (!stop_ && !window.empty() && window.top().log_time_ns + window_ns < newest_ns) {
      emit(window.top());
      window.pop();
    }
    return !stop_;
  });
  while (!stop_ && !window.empty()) {
    emit(window.top());
    window.pop();
  }
  report->recording_span_s += static_cast<double>(last_played_ns - first_played_ns) / kNsPerS;
  if (!read) {
    report->damage = read.message();
    node_.log().warn("{}: played what was there ({} messages)", read.message(), report->published);
  }
  return core::Status::ok();
}

bool BagPlayer::wait_until(std::int64_t steady_deadline_ns) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto deadline = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(steady_deadline_ns));
  wake_.wait_until(lock, deadline, [this] { return stop_.load(); });
  return !stop_;
}

void BagPlayer::publish_clock_until(std::uint64_t log_time_ns, std::int64_t steady_deadline_ns) {
  if (!clock_) return;
  const auto period_ns = to_ns(1.0 / options_.clock_rate_hz);
  for (std::int64_t now = core::steady_ns(); now + period_ns < steady_deadline_ns && !stop_;
       now = core::steady_ns()) {
    if (!wait_until(now + period_ns)) return;
    const auto elapsed_log_ns = static_cast<double>(core::steady_ns() - steady_origin_ns_) * options_.rate;
    const std::uint64_t clock_ns =
        std::min(log_time_ns, log_origin_ns_ + static_cast<std::uint64_t>(std::max(0.0, elapsed_log_ns)));
    publish_clock(clock_ns);
  }
}

void BagPlayer::publish_clock(std::uint64_t clock_ns) {
  if (!clock_ || clock_ns <= clock_last_ns_) return;
  rosgraph_msgs::msg::Clock clock;
  clock.clock(core::to_time_msg(static_cast<std::int64_t>(clock_ns)));
  clock_->publish(clock);
  clock_last_ns_ = clock_ns;
}

void BagPlayer::publish(const Pending& message, PlayReport* report) {
  if (steady_origin_ns_ == 0) {
    steady_origin_ns_ = core::steady_ns();
    log_origin_ns_ = message.log_time_ns;
  }
  const auto offset_ns = static_cast<double>(message.log_time_ns - log_origin_ns_) / options_.rate;
  const std::int64_t deadline_ns = steady_origin_ns_ + static_cast<std::int64_t>(offset_ns);
  publish_clock_until(message.log_time_ns, deadline_ns);
  if (!wait_until(deadline_ns)) return;
  publish_clock(message.log_time_ns);
  const Channel& channel = channels_.at(message.channel_id);
  channel.publisher->publish(message.raw);
  ++report->published;
  ++report->per_topic[channel.topic];
}

}  // namespace endoscan::bag
