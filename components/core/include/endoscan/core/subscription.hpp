#pragma once
/// @file subscription.hpp
/// Typed and raw subscriptions whose callbacks run on the owning component's executor.

#include "endoscan/core/context.hpp"
#include "endoscan/core/executor.hpp"
#include "endoscan/core/qos.hpp"
#include "endoscan/core/status.hpp"
#include "endoscan/core/wire_type.hpp"

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace endoscan::core {

/// Facts about one received sample beyond its content.
struct MessageInfo {
  std::int64_t source_timestamp_ns = 0;     ///< when the writer wrote it (writer's clock)
  std::int64_t reception_timestamp_ns = 0;  ///< when it arrived here
};

/// The Fast DDS side of a subscription. The middleware's listener thread only flags new
/// data and posts one take job to the executor; the executor thread takes the samples and
/// runs the user callback, so callbacks never block Fast DDS. A job delivers one sample and
/// queues the next behind the jobs already waiting: after a stall, the backlogs of a
/// component's subscriptions interleave, so a burst of images is not all processed before the
/// poses that arrived beside them.
class SubscriptionBase : public eprosima::fastdds::dds::DataReaderListener,
                         public std::enable_shared_from_this<SubscriptionBase> {
 public:
  SubscriptionBase(Context& context, Executor& executor, std::string ros_topic,
                   std::string dds_type,
                   std::shared_ptr<eprosima::fastdds::dds::TopicDataType> typed,
                   const QosProfile& qos);
  ~SubscriptionBase() override;
  SubscriptionBase(const SubscriptionBase&) = delete;
  SubscriptionBase& operator=(const SubscriptionBase&) = delete;

  /// Creates the reader; call after the object is owned by a shared_ptr.
  Status init();
  /// Number of publishers matched right now.
  int matched_count() const;
  const std::string& topic() const { return ros_topic_; }
  /// Delivers every sample that has arrived, now. Only on the owning executor's thread: for a
  /// callback that needs another topic's newest samples first (the mosaicker takes the
  /// camera's poses before each frame, so that a backlog of frames is not matched to stale ones).
  void deliver_pending() {
    while (deliver_one()) {
    }
  }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;

 protected:
  /// Takes and delivers one available sample; false when none was left. Executor thread.
  virtual bool deliver_one() = 0;
  /// Takes one sample into `sample`; false when none is left.
  bool take_one(WireSample* sample, MessageInfo* info);

 private:
  Context& context_;
  Executor& executor_;
  std::string ros_topic_;
  std::string dds_type_;
  std::shared_ptr<eprosima::fastdds::dds::TopicDataType> typed_;
  QosProfile qos_;
  eprosima::fastdds::dds::Topic* topic_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  void schedule_take();

  std::atomic<bool> take_pending_{false};
};

/// Delivers messages of the generated type T to `callback` on the executor thread.
template <class T>
class Subscription : public SubscriptionBase {
 public:
  using Callback = std::function<void(const T&, const MessageInfo&)>;
  Subscription(Context& context, Executor& executor, std::string ros_topic, std::string dds_type,
               std::shared_ptr<eprosima::fastdds::dds::TopicDataType> typed,
               const QosProfile& qos, Callback callback)
      : SubscriptionBase(context, executor, std::move(ros_topic), std::move(dds_type),
                         std::move(typed), qos),
        callback_(std::move(callback)) {}

 protected:
  bool deliver_one() override {
    T message;
    WireSample sample{&message, nullptr};
    MessageInfo info;
    if (!take_one(&sample, &info)) return false;
    callback_(message, info);
    return true;
  }

 private:
  Callback callback_;
};

/// Delivers serialized CDR (with encapsulation header) of any type: recorder, topic tools.
class RawSubscription : public SubscriptionBase {
 public:
  using Callback = std::function<void(const RawMessage&, const MessageInfo&)>;
  RawSubscription(Context& context, Executor& executor, std::string ros_topic,
                  std::string dds_type, const QosProfile& qos, Callback callback)
      : SubscriptionBase(context, executor, std::move(ros_topic), std::move(dds_type), nullptr,
                         qos),
        callback_(std::move(callback)) {}

 protected:
  bool deliver_one() override {
    RawMessage message;
    WireSample sample{nullptr, &message};
    MessageInfo info;
    if (!take_one(&sample, &info)) return false;
    callback_(message, info);
    return true;
  }

 private:
  Callback callback_;
};

}  // namespace endoscan::core
