#pragma once
/// @file node.hpp
/// A named participant in the ROS graph: what a component builds its I/O from.

#include "endoscan/core/clock.hpp"
#include "endoscan/core/context.hpp"
#include "endoscan/core/executor.hpp"
#include "endoscan/core/names.hpp"
#include "endoscan/core/params.hpp"
#include "endoscan/core/publisher.hpp"
#include "endoscan/core/qos.hpp"
#include "endoscan/core/subscription.hpp"

#include <endoscan/msgs.hpp>
#include <spdlog/logger.h>

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

namespace endoscan::core {

/// What a component sees of the middleware: named like a ROS 2 node, it creates publishers,
/// subscriptions and timers, reads its parameters, logs under its own name and tells the
/// time. Each node has its own executor thread, started by start() once the component is
/// constructed, so no callback runs during construction. Several nodes share the process's
/// Context (one DomainParticipant); a component runs the same composed or alone.
///
/// QoS of every endpoint can be overridden with the ROS 2 parameters
/// `qos_overrides.<topic>.<publisher|subscription>.{reliability,durability,history,depth}`;
/// `use_sim_time` switches the clock to /clock. Topic remappings (from the launch file)
/// apply to every name the component asks for.
class Node {
 public:
  Node(Context& context, std::string name, Params params,
       std::map<std::string, std::string> remappings = {});
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  template <class T>
  std::shared_ptr<Publisher<T>> create_publisher(const std::string& topic, const QosProfile& qos);

  template <class T>
  std::shared_ptr<Subscription<T>> create_subscription(
      const std::string& topic, const QosProfile& qos,
      std::function<void(const T&, const MessageInfo&)> callback);

  template <class T>
  std::shared_ptr<Subscription<T>> create_subscription(const std::string& topic,
                                                       const QosProfile& qos,
                                                       std::function<void(const T&)> callback) {
    return create_subscription<T>(
        topic, qos, [callback = std::move(callback)](const T& msg, const MessageInfo&) {
          callback(msg);
        });
  }

  /// `ros_type` as "pkg/msg/Type".
  std::shared_ptr<RawPublisher> create_raw_publisher(const std::string& topic,
                                                     const std::string& ros_type,
                                                     const QosProfile& qos);
  std::shared_ptr<RawSubscription> create_raw_subscription(const std::string& topic,
                                                           const std::string& ros_type,
                                                           const QosProfile& qos,
                                                           RawSubscription::Callback callback);

  /// Calls `callback` every `period_s` of this node's clock, on the executor thread.
  std::shared_ptr<Timer> create_timer(double period_s, std::function<void()> callback);

  /// Starts delivering callbacks; the host calls it after constructing the component.
  void start();
  /// Stops callbacks; the host calls it before destroying the component.
  void stop();

  const std::string& name() const { return name_; }
  const Params& params() const { return params_; }
  spdlog::logger& log() const { return *logger_; }
  const Clock& clock() const { return clock_; }
  std::int64_t now_ns() const { return clock_.now_ns(); }
  Context& context() { return context_; }
  Executor& executor() { return executor_; }
  /// The fully resolved topic name (absolute, remapped); throws on an invalid name.
  std::string resolve_topic(const std::string& topic) const;

 private:
  QosProfile resolve_qos(const std::string& topic, const char* endpoint_kind,
                         const QosProfile& preset) const;
  template <class Endpoint>
  std::shared_ptr<Endpoint> checked(std::shared_ptr<Endpoint> endpoint);

  Context& context_;
  std::string name_;
  Params params_;
  std::map<std::string, std::string> remappings_;
  std::shared_ptr<spdlog::logger> logger_;
  Clock clock_;
  Executor executor_;
  std::shared_ptr<Subscription<rosgraph_msgs::msg::Clock>> clock_subscription_;
};

template <class Endpoint>
std::shared_ptr<Endpoint> Node::checked(std::shared_ptr<Endpoint> endpoint) {
  if (Status status = endpoint->init(); !status) {
    throw std::runtime_error(name_ + ": " + status.message());
  }
  return endpoint;
}

template <class T>
std::shared_ptr<Publisher<T>> Node::create_publisher(const std::string& topic,
                                                     const QosProfile& qos) {
  using Traits = msgs::MsgTraits<T>;
  const std::string resolved = resolve_topic(topic);
  return checked(std::make_shared<Publisher<T>>(
      context_, resolved, Traits::dds_type, std::make_shared<typename Traits::PubSubType>(),
      resolve_qos(resolved, "publisher", qos)));
}

template <class T>
std::shared_ptr<Subscription<T>> Node::create_subscription(
    const std::string& topic, const QosProfile& qos,
    std::function<void(const T&, const MessageInfo&)> callback) {
  using Traits = msgs::MsgTraits<T>;
  const std::string resolved = resolve_topic(topic);
  return checked(std::make_shared<Subscription<T>>(
      context_, executor_, resolved, Traits::dds_type,
      std::make_shared<typename Traits::PubSubType>(),
      resolve_qos(resolved, "subscription", qos), std::move(callback)));
}

/// builtin_interfaces/Time from nanoseconds since the epoch, and back.
builtin_interfaces::msg::Time to_time_msg(std::int64_t time_ns);
std::int64_t from_time_msg(const builtin_interfaces::msg::Time& time);

}  // namespace endoscan::core
