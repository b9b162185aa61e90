#include "endoscan/core/node.hpp"

#include "endoscan/core/logging.hpp"

#include <cmath>

namespace endoscan::core {

namespace {
constexpr std::int64_t kNsPerSecond = 1'000'000'000LL;
const std::vector<std::string> kReliabilityChoices = {"reliable", "best_effort"};
const std::vector<std::string> kDurabilityChoices = {"volatile", "transient_local"};
const std::vector<std::string> kHistoryChoices = {"keep_last", "keep_all"};

// Names are taken from the root namespace: "chatter" is "/chatter".
std::string absolute_name(const std::string& name) {
  return name.empty() || name.front() == '/' ? name : "/" + name;
}

Clock::Source clock_source(const Params& params) {
  const bool use_sim_time =
      params.declare("use_sim_time", false, "Take the time from /clock (simulation, replay)");
  return use_sim_time ? Clock::Source::kSimulation : Clock::Source::kSystem;
}
}  // namespace

Node::Node(Context& context, std::string name, Params params,
           std::map<std::string, std::string> remappings)
    : context_(context),
      name_(std::move(name)),
      params_(std::move(params)),
      remappings_(std::move(remappings)),
      logger_(logger(name_)),
      clock_(clock_source(params_)),
      executor_(name_, clock_) {
  if (clock_.is_simulation()) {
    clock_subscription_ = create_subscription<rosgraph_msgs::msg::Clock>(
        "/clock", QosProfile::sensor_data().with_depth(1),
        [this](const rosgraph_msgs::msg::Clock& msg) {
          clock_.set_simulation_time_ns(from_time_msg(msg.clock()));
        });
  }
}

Node::~Node() { stop(); }

void Node::start() { executor_.start(); }

void Node::stop() { executor_.stop(); }

std::string Node::resolve_topic(const std::string& topic) const {
  std::string resolved = absolute_name(topic);
  // Either side of a remapping may be written relative ("chatter: other" in a launch file).
  for (const auto& [from, to] : remappings_) {
    if (absolute_name(from) == resolved) {
      resolved = absolute_name(to);
      break;
    }
  }
  const std::string error = topic_name_error(resolved);
  if (!error.empty()) throw std::runtime_error(name_ + ": '" + resolved + "': " + error);
  return resolved;
}

QosProfile Node::resolve_qos(const std::string& topic, const char* endpoint_kind,
                             const QosProfile& preset) const {
  const std::string prefix = "qos_overrides." + topic + "." + endpoint_kind + ".";
  QosProfile qos = preset;
  const std::string what = std::string(" of the ") + endpoint_kind + " on " + topic;
  parse(params_.declare(prefix + "reliability", to_string(preset.reliability),
                        "Reliability" + what, kReliabilityChoices),
        &qos.reliability);
  parse(params_.declare(prefix + "durability", to_string(preset.durability),
                        "Durability" + what, kDurabilityChoices),
        &qos.durability);
  parse(params_.declare(prefix + "history", to_string(preset.history), "History" + what,
                        kHistoryChoices),
        &qos.history);
  qos.depth = static_cast<std::uint32_t>(params_.declare(
      prefix + "depth", static_cast<std::int64_t>(preset.depth), "History depth" + what,
      Range{1.0, 100000.0}));
  return qos;
}

std::shared_ptr<RawPublisher> Node::create_raw_publisher(const std::string& topic,
                                                         const std::string& ros_type,
                                                         const QosProfile& qos) {
  const std::string resolved = resolve_topic(topic);
  return checked(std::make_shared<RawPublisher>(context_, resolved, ros_type_to_dds(ros_type),
                                                nullptr, resolve_qos(resolved, "publisher", qos)));
}

std::shared_ptr<RawSubscription> Node::create_raw_subscription(
    const std::string& topic, const std::string& ros_type, const QosProfile& qos,
    RawSubscription::Callback callback) {
  const std::string resolved = resolve_topic(topic);
  return checked(std::make_shared<RawSubscription>(
      context_, executor_, resolved, ros_type_to_dds(ros_type),
      resolve_qos(resolved, "subscription", qos), std::move(callback)));
}

std::shared_ptr<Timer> Node::create_timer(double period_s, std::function<void()> callback) {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw std::runtime_error(name_ + ": timer period must be a positive number of seconds");
  }
  return executor_.add_timer(static_cast<std::int64_t>(period_s * kNsPerSecond),
                             std::move(callback));
}

builtin_interfaces::msg::Time to_time_msg(std::int64_t time_ns) {
  builtin_interfaces::msg::Time time;
  std::int64_t sec = time_ns / kNsPerSecond;
  std::int64_t nanosec = time_ns % kNsPerSecond;
  if (nanosec < 0) {
    nanosec += kNsPerSecond;
    --sec;
  }
  time.sec(static_cast<std::int32_t>(sec));
  time.nanosec(static_cast<std::uint32_t>(nanosec));
  return time;
}

std::int64_t from_time_msg(const builtin_interfaces::msg::Time& time) {
  return static_cast<std::int64_t>(time.sec()) * kNsPerSecond + time.nanosec();
}

}  // namespace endoscan::core
