#include "recorder_component.hpp"

#include "endoscan/core/msg_schema.hpp"
#include "endoscan/core/names.hpp"
#include "offered_qos.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>

namespace endoscan::bag {
namespace {

constexpr double kNsPerS = 1e9;
constexpr double kBytesPerMiB = 1024.0 * 1024.0;

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::string default_recording_name() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char name[64];
  std::strftime(name, sizeof name, "endoscan_%Y_%m_%d-%H_%M_%S.mcap", &local);
  return name;
}

RecorderComponent::RecorderComponent(core::Node& node, const core::Params& params) : node_(node) {
  declare_options(params);
  if (core::Status status = open_discovery(); !status) throw std::runtime_error(status.message());
  tick_timer_ = node_.create_timer(0.25, [this] { on_tick(); });
}

void RecorderComponent::declare_options(const core::Params& params) {
  output_ = params.declare("output", "", "MCAP file to write (empty: endoscan_<date>-<time>.mcap here)");
  if (output_.empty()) output_ = default_recording_name();
  const auto topics = params.declare("topics", std::vector<std::string>{},
                                     "Topics to record (names as in ROS 2; remappings apply)");
  all_ = params.declare("all", false, "Record every ROS topic discovery finds (then `topics` is ignored)");
  const std::string compression = params.declare("compression", "zstd", "Chunk compression",
                                                 {"zstd", "lz4", "none"});
  (void)parse_compression(compression, &writer_options_.compression);
  writer_options_.zstd_level = params.declare("zstd_level", 1, "zstd level: 1 keeps up with camera images on one core", core::Range{1, 19});
  writer_options_.chunk_size_bytes = static_cast<std::size_t>(params.declare(
      "chunk_size_bytes", std::int64_t{4} << 20, "A chunk is written out at this size",
      core::Range{1024.0, 1073741824.0}));
  writer_options_.chunk_max_duration_ns = static_cast<std::int64_t>(
      params.declare("chunk_max_duration_s", 1.0,
                     "...or at this age: what a killed recorder can lose at most", core::Range{0.05, 60.0}) *
      kNsPerS);
  const double discovery_period_s = params.declare(
      "discovery_period_s", 0.2, "How often new topics are looked for", core::Range{0.01, 10.0});
  progress_period_ns_ = static_cast<std::int64_t>(
      params.declare("progress_period_s", 10.0, "A progress line this often", core::Range{0.5, 3600.0}) * kNsPerS);
  if (!all_ && topics.empty()) {
    throw core::ParameterError(params.node_name() + ": topics: give at least one topic, or set all: true");
  }
  for (const std::string& topic : topics) requested_.insert(node_.resolve_topic(topic));
  discovery_timer_ = node_.create_timer(discovery_period_s, [this] { discover(); });
}

core::Status RecorderComponent::open_discovery() {
  core::ContextOptions options = node_.context().options();
  options.participant_name = node_.name() + "_recorder";
  options.listener = &graph_;
  return core::Context::create(options, &discovery_context_);
}

// On the first tick, not in the constructor: `endoscan run recorder --list-params` builds the
// component without starting it and must not create a file.
bool RecorderComponent::ensure_open() {
  if (writer_.is_open() || failed_) return !failed_;
  if (core::Status status = writer_.open(output_, writer_options_); !status) {
    fail(status);
    return false;
  }
  node_.log().info("recording {} to {} ({} chunks)",
                   all_ ? std::string("every topic") : std::to_string(requested_.size()) + " topic(s)",
                   output_, mcap_name(writer_options_.compression));
  return true;
}

RecorderComponent::~RecorderComponent() {
  discovery_timer_.reset();
  tick_timer_.reset();
  topics_.clear();  // the readers go before their participant
  discovery_context_.reset();
  if (!writer_.is_open()) return;
  const McapStatistics stats = writer_.statistics();
  const std::uint64_t bytes = writer_.bytes_written();
  if (core::Status status = writer_.close(); !status) {
    node_.log().error("{}", status.message());
    return;
  }
  node_.log().info("closed {}: {} messages on {} topics, {:.1f} MiB", output_, stats.message_count,
                   stats.channel_count, static_cast<double>(bytes) / kBytesPerMiB);
}

bool RecorderComponent::wanted(const std::string& topic) const {
  if (all_) return topic.front() == '/';
  return requested_.count(topic) != 0;
}

void RecorderComponent::discover() {
  if (!ensure_open()) return;
  for (const auto& [topic, types] : graph_.topics()) {
    if (topics_.count(topic) != 0 || skipped_.count(topic) != 0 || !wanted(topic)) continue;
    std::vector<core::EndpointInfo> publishers;
    for (const auto& endpoint : graph_.endpoints(topic)) {
      if (endpoint.is_publisher) publishers.push_back(endpoint);
    }
    if (!publishers.empty()) subscribe(topic, publishers);
  }
}

void RecorderComponent::subscribe(const std::string& topic,
                                  const std::vector<core::EndpointInfo>& publishers) {
  const std::string& type = publishers.front().ros_type;
  std::vector<core::QosProfile> offers;
  offers.reserve(publishers.size());
  for (const auto& publisher : publishers) offers.push_back(publisher.qos);
  std::uint16_t channel_id = 0;
  if (core::Status status = add_channel(topic, type, offers, &channel_id); !status) {
    if (failed_) return;
    skipped_.insert(topic);
    node_.log().warn("not recording {}: {}", topic, status.message());
    return;
  }
  // The request adapted to the offers, as rosbag2 does, so that every publisher matches.
  const core::QosProfile qos = core::request_matching_all(offers, core::QosProfile::default_profile().with_depth(100));
  RecordedTopic recorded;
  recorded.channel_id = channel_id;
  recorded.subscription = std::make_shared<core::RawSubscription>(
      *discovery_context_, node_.executor(), topic, core::ros_type_to_dds(type), qos,
      [this, channel_id](const core::RawMessage& message, const core::MessageInfo& info) {
        on_message(channel_id, message, info);
      });
  if (core::Status status = recorded.subscription->init(); !status) {
    node_.log().warn("not recording {}: {}", topic, status.message());
    skipped_.insert(topic);
    return;
  }
  node_.log().info("recording {} [{}] ({})", topic, type, core::describe(qos));
  topics_[topic] = std::move(recorded);
}

core::Status RecorderComponent::add_channel(const std::string& topic, const std::string& type,
                                            const std::vector<core::QosProfile>& offers,
                                            std::uint16_t* channel_id) {
  auto schema = schema_ids_.find(type);
  if (schema == schema_ids_.end()) {
    const auto text = core::MsgSchemaRegistry::builtin().mcap_schema_text(type);
    if (!text) return core::Status::error("no message definition of " + type + " is built in (idl/)");
    std::uint16_t id = 0;
    if (core::Status status = writer_.add_schema(type, "ros2msg", *text, &id); !status) {
      fail(status);
      return status;
    }
    schema = schema_ids_.emplace(type, id).first;
  }
  core::Status status = writer_.add_channel(schema->second, topic, "cdr",
                                            {{"offered_qos_profiles", offered_qos_yaml(offers)}}, channel_id);
  if (!status) fail(status);
  return status;
}

void RecorderComponent::on_message(std::uint16_t channel_id, const core::RawMessage& message,
                                   const core::MessageInfo& info) {
  if (failed_) return;
  const std::int64_t log_ns = info.reception_timestamp_ns > 0 ? info.reception_timestamp_ns : wall_ns();
  const core::Status status =
      writer_.write(channel_id, static_cast<std::uint64_t>(log_ns),
                    static_cast<std::uint64_t>(std::max<std::int64_t>(info.source_timestamp_ns, 0)),
                    message.bytes.data(), message.bytes.size());
  if (!status) fail(status);
}

void RecorderComponent::on_tick() {
  if (!ensure_open()) return;
  if (core::Status status = writer_.flush_if_due(static_cast<std::uint64_t>(wall_ns())); !status) {
    fail(status);
    return;
  }
  log_progress();
}

void RecorderComponent::log_progress() {
  const std::int64_t now = core::steady_ns();
  if (next_progress_ns_ == 0) next_progress_ns_ = now + progress_period_ns_;
  if (now < next_progress_ns_) return;
  next_progress_ns_ = now + progress_period_ns_;
  node_.log().info("{} messages on {} topics, {:.1f} MiB in {}", writer_.statistics().message_count,
                   topics_.size(), static_cast<double>(writer_.bytes_written()) / kBytesPerMiB, output_);
}

void RecorderComponent::fail(const core::Status& status) {
  if (failed_) return;
  failed_ = true;
  if (!writer_.is_open()) {
    node_.log().error("not recording: {}. Choose another output (a writable folder)", status.message());
    return;
  }
  node_.log().error("recording stopped: {}. Free some space or record fewer topics, then start "
                    "again; the file so far is readable with endoscan bag info / bag recover",
                    status.message());
}

}  // namespace endoscan::bag
