#pragma once
/// @file publisher.hpp
/// Typed and raw publishers on a ROS 2 topic.

#include "endoscan/core/context.hpp"
#include "endoscan/core/qos.hpp"
#include "endoscan/core/status.hpp"
#include "endoscan/core/wire_type.hpp"

#include <fastdds/dds/publisher/DataWriter.hpp>

#include <memory>
#include <string>

namespace endoscan::core {

/// The Fast DDS side of a publisher: topic, writer and QoS, independent of the message type.
/// Writing never throws; a failed write (no memory, a reliable writer blocked longer than
/// its max_blocking_time) returns false so the caller can count it.
class PublisherBase {
 public:
  PublisherBase(Context& context, std::string ros_topic, std::string dds_type,
                std::shared_ptr<eprosima::fastdds::dds::TopicDataType> typed,
                const QosProfile& qos);
  virtual ~PublisherBase();
  PublisherBase(const PublisherBase&) = delete;
  PublisherBase& operator=(const PublisherBase&) = delete;

  /// Creates the writer; the object is unusable when this fails.
  Status init();
  /// Number of subscriptions matched right now (in any process, any DDS vendor).
  int matched_count() const;
  const std::string& topic() const { return ros_topic_; }
  const QosProfile& qos() const { return qos_; }

 protected:
  bool write(WireSample* sample);

 private:
  Context& context_;
  std::string ros_topic_;
  std::string dds_type_;
  std::shared_ptr<eprosima::fastdds::dds::TopicDataType> typed_;
  QosProfile qos_;
  eprosima::fastdds::dds::Topic* topic_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

/// Publishes messages of the generated type T (e.g. geometry_msgs::msg::PoseStamped).
template <class T>
class Publisher : public PublisherBase {
 public:
  using PublisherBase::PublisherBase;
  bool publish(const T& message) {
    WireSample sample{const_cast<T*>(&message), nullptr};
    return write(&sample);
  }
};

/// Publishes already-serialized CDR (with its encapsulation header) under a type name known
/// only at run time: replay of recordings and topic tools.
class RawPublisher : public PublisherBase {
 public:
  using PublisherBase::PublisherBase;
  bool publish(const RawMessage& message) {
    WireSample sample{nullptr, const_cast<RawMessage*>(&message)};
    return write(&sample);
  }
};

}  // namespace endoscan::core
