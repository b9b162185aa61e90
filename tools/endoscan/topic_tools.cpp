#include "topic_tools.hpp"

#include "endoscan/core/graph.hpp"
#include "endoscan/core/host.hpp"
#include "endoscan/core/logging.hpp"
#include "endoscan/core/msg_schema.hpp"
#include "endoscan/core/node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <mutex>
#include <numeric>

namespace endoscan::cli {
namespace {

constexpr double kPollS = 0.05;
constexpr double kNsPerSecond = 1e9;

/// A participant that watches discovery, and a node for the tool's own subscription.
class ToolSession {
 public:
  core::Status open(const std::string& name) {
    core::ContextOptions options;
    options.participant_name = name;
    options.listener = &graph_;
    core::Status status = core::ContextOptions::from_environment(&options);
    if (status) status = core::Context::create(options, &context_);
    if (status) node_ = std::make_unique<core::Node>(*context_, name, core::Params());
    return status;
  }
  ~ToolSession() {
    if (node_) node_->stop();
    subscription_.reset();
    node_.reset();
  }
  core::GraphWatcher& graph() { return graph_; }
  core::Node& node() { return *node_; }
  std::shared_ptr<core::RawSubscription> subscription_;

 private:
  core::GraphWatcher graph_;
  std::unique_ptr<core::Context> context_;
  std::unique_ptr<core::Node> node_;
};

// Waits for shutdown or `seconds`; false when a shutdown signal came.
bool sleep_unless_signalled(double seconds) {
  return core::wait_for_shutdown_signal(seconds) == 0;
}

// Finds a publisher of `topic`; fills its type and a QoS that matches every publisher.
core::Status find_publisher(ToolSession& session, const std::string& topic, double wait_s,
                            std::string* type, core::QosProfile* qos) {
  const std::int64_t deadline_ns = core::steady_ns() + static_cast<std::int64_t>(wait_s * kNsPerSecond);
  while (core::steady_ns() < deadline_ns) {
    std::vector<core::EndpointInfo> publishers;
    for (const auto& endpoint : session.graph().endpoints(topic)) {
      if (endpoint.is_publisher) publishers.push_back(endpoint);
    }
    if (!publishers.empty()) {
      if (type->empty()) *type = publishers.front().ros_type;
      std::vector<core::QosProfile> offers;
      offers.reserve(publishers.size());
      for (const auto& publisher : publishers) offers.push_back(publisher.qos);
      *qos = core::request_matching_all(offers);
      return core::Status::ok();
    }
    if (!sleep_unless_signalled(kPollS)) return core::Status::error("interrupted");
  }
  return core::Status::error("no publisher of " + topic + " found in " +
                             std::to_string(static_cast<int>(wait_s)) +
                             " s (check the name with `endoscan topic list`, and ROS_DOMAIN_ID)");
}

core::Status subscribe(ToolSession& session, const std::string& name, const std::string& topic,
                       std::string* type, double wait_s, core::RawSubscription::Callback callback) {
  if (core::Status status = session.open(name); !status) return status;
  core::QosProfile qos = core::QosProfile::sensor_data().with_depth(100);
  if (core::Status status = find_publisher(session, topic, wait_s, type, &qos); !status) {
    return status;
  }
  session.subscription_ = session.node().create_raw_subscription(topic, *type, qos,
                                                                 std::move(callback));
  session.node().start();
  return core::Status::ok();
}

int fail(const core::Status& status) {
  std::cerr << "error: " << status.message() << "\n";
  return 1;
}

struct RateWindow {
  std::deque<std::int64_t> arrivals_ns;
  std::size_t limit = 0;
  void add(std::int64_t now_ns) {
    arrivals_ns.push_back(now_ns);
    if (arrivals_ns.size() > limit) arrivals_ns.pop_front();
  }
  void print() const {
    if (arrivals_ns.size() < 2) {
      std::printf("no new messages\n");
      return;
    }
    std::vector<double> periods_s;
    for (std::size_t i = 1; i < arrivals_ns.size(); ++i) {
      periods_s.push_back(static_cast<double>(arrivals_ns[i] - arrivals_ns[i - 1]) / kNsPerSecond);
    }
    const double mean = std::accumulate(periods_s.begin(), periods_s.end(), 0.0) /
                        static_cast<double>(periods_s.size());
    double variance = 0.0;
    for (const double period : periods_s) variance += (period - mean) * (period - mean);
    variance /= static_cast<double>(periods_s.size());
    const auto [min_it, max_it] = std::minmax_element(periods_s.begin(), periods_s.end());
    std::printf("average rate: %.3f\n\tmin: %.3fs max: %.3fs std dev: %.5fs window: %zu\n",
                1.0 / mean, *min_it, *max_it, std::sqrt(variance), arrivals_ns.size());
    std::fflush(stdout);
  }
};

}  // namespace

int topic_list(const TopicListOptions& options) {
  ToolSession session;
  if (core::Status status = session.open("endoscan_topic_list"); !status) return fail(status);
  if (!sleep_unless_signalled(options.wait_s)) return 130;
  for (const auto& [topic, types] : session.graph().topics(options.include_non_ros)) {
    std::string line = topic;
    if (options.show_types) {
      std::string joined;
      for (const auto& type : types) joined += (joined.empty() ? "" : ", ") + type;
      line += " [" + joined + "]";
    }
    std::printf("%s\n", line.c_str());
  }
  return 0;
}

int topic_echo(const TopicEchoOptions& options) {
  ToolSession session;
  std::string type = options.type;
  core::PrintOptions print;
  print.max_array_elements = options.full ? 0 : print.max_array_elements;
  std::atomic<int> printed{0};
  const auto& registry = core::MsgSchemaRegistry::builtin();
  auto on_message = [&](const core::RawMessage& message, const core::MessageInfo&) {
    if (options.count > 0 && printed.load() >= options.count) return;
    std::string yaml;
    const core::Status status = core::cdr_to_yaml(registry, type, message.bytes.data(),
                                                  message.bytes.size(), print, &yaml);
    if (!status) std::fprintf(stderr, "cannot decode a %s: %s\n", type.c_str(),
                              status.message().c_str());
    std::printf("%s%s---\n", yaml.c_str(), (!yaml.empty() && yaml.back() == '\n') ? "" : "\n");
    std::fflush(stdout);
    ++printed;
  };
  const core::Status status =
      subscribe(session, "endoscan_topic_echo", options.topic, &type, options.wait_s, on_message);
  if (!status) return fail(status);
  if (registry.find(type) == nullptr) {
    return fail(core::Status::error("no message definition for " + type));
  }
  while (options.count == 0 || printed.load() < options.count) {
    if (!sleep_unless_signalled(kPollS)) break;
  }
  return 0;
}

int topic_hz(const TopicHzOptions& options) {
  ToolSession session;
  std::string type = options.type;
  std::mutex mutex;
  RateWindow window;
  window.limit = options.window;
  auto on_message = [&](const core::RawMessage&, const core::MessageInfo&) {
    std::lock_guard<std::mutex> lock(mutex);
    window.add(core::steady_ns());
  };
  const core::Status status =
      subscribe(session, "endoscan_topic_hz", options.topic, &type, options.wait_s, on_message);
  if (!status) return fail(status);
  const int reports = options.duration_s > 0.0 ? static_cast<int>(std::ceil(options.duration_s)) : -1;
  for (int report = 0; reports < 0 || report < reports; ++report) {
    if (!sleep_unless_signalled(1.0)) break;
    std::lock_guard<std::mutex> lock(mutex);
    window.print();
  }
  return 0;
}

}  // namespace endoscan::cli
