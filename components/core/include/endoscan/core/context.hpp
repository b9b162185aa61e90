#pragma once
/// @file context.hpp
/// The process's one DomainParticipant, created in one place from one set of options.

#include "endoscan/core/qos.hpp"
#include "endoscan/core/status.hpp"
#include "endoscan/core/wire_type.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace endoscan::core {

/// Which transports carry user data. Discovery follows the same choice.
enum class TransportKind {
  kShmAndUdp,  ///< default: shared memory between processes on this machine, UDPv4 otherwise
  kUdp,        ///< UDPv4 only: across machines, and to test what crosses a network
  kShm,        ///< shared memory only, discovery included: one machine, no sockets at all
};

/// How the participant talks to the network. Defaults suit one machine or a LAN; every
/// field can come from the environment (see from_environment()).
struct TransportOptions {
  TransportKind kind = TransportKind::kShmAndUdp;
  /// Restrict UDP to 127.0.0.1 and discover by unicast (ROS_LOCALHOST_ONLY=1 or
  /// ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, as in ROS 2).
  bool localhost_only = false;
  /// Unicast discovery peers for networks without multicast (ROS_STATIC_PEERS, ';'-separated).
  std::vector<std::string> static_peers;
  /// Restrict UDP to these local addresses (ENDOSCAN_INTERFACES, ','-separated IPv4).
  std::vector<std::string> interfaces;
  /// A 720x576 bgr8 image is 1.24 MB; Fast DDS's default 512 KiB segment drops it.
  std::uint32_t shm_segment_bytes = 32U << 20U;
  /// Socket buffers for 64 KB fragments of camera images; the kernel caps them at
  /// net.core.{r,w}mem_max.
  std::uint32_t socket_buffer_bytes = 4U << 20U;
};

/// Everything needed to create the process's participant.
struct ContextOptions {
  int domain_id = 0;  ///< ROS_DOMAIN_ID
  std::string participant_name = "endoscan";
  TransportOptions transport;
  /// Receives discovery events from the start (topic tools); not owned, may be null.
  eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr;

  /// Reads ROS_DOMAIN_ID, ENDOSCAN_TRANSPORT (shm+udp | udp | shm), ROS_LOCALHOST_ONLY,
  /// ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_STATIC_PEERS, ENDOSCAN_INTERFACES. A malformed value
  /// is an error naming the variable.
  static Status from_environment(ContextOptions* out);
};

Status parse_transport_kind(const std::string& text, TransportKind* out);
const char* to_string(TransportKind kind);

/// Owns the process's DomainParticipant and the Fast DDS entities that composed components
/// share: one Publisher, one Subscriber, one WireType per type name and one Topic per topic
/// name (Fast DDS allows each only once per participant). This is the single place where
/// participants are made, so transport, discovery and, later, DDS Security settings apply
/// to every component alike.
class Context {
 public:
  static Status create(const ContextOptions& options, std::unique_ptr<Context>* out);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  /// The registered WireType for `dds_type`; `typed` (may be null) is attached to it.
  std::shared_ptr<WireType> wire_type(const std::string& dds_type,
                                      const std::shared_ptr<eprosima::fastdds::dds::TopicDataType>& typed);
  /// The shared Topic, created on first use; error if the topic exists with another type.
  Status acquire_topic(const std::string& dds_topic, const std::string& dds_type,
                       eprosima::fastdds::dds::Topic** out);
  void release_topic(eprosima::fastdds::dds::Topic* topic);

  eprosima::fastdds::dds::DomainParticipant* participant() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  const ContextOptions& options() const { return options_; }

 private:
  explicit Context(ContextOptions options) : options_(std::move(options)) {}

  ContextOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<WireType>> types_;
  std::map<eprosima::fastdds::dds::Topic*, int> topic_users_;
};

/// Fast DDS QoS for our profile, with the settings ROS 2's rmw_fastrtps uses for
/// variable-size samples (payload pools that grow, no data sharing).
eprosima::fastdds::dds::DataWriterQos to_writer_qos(const QosProfile& qos);
eprosima::fastdds::dds::DataReaderQos to_reader_qos(const QosProfile& qos);

}  // namespace endoscan::core
