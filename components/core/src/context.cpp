#include "endoscan/core/context.hpp"

#include "endoscan/core/logging.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstdlib>
#include <sstream>

namespace endoscan::core {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

namespace {

// ROS 2 caps domain ids so that RTPS ports stay below 65535.
constexpr int kMaxDomainId = 232;
// Unicast discovery probes this many participant ids per peer (one per process).
constexpr std::uint32_t kInitialPeersRange = 32;
constexpr std::uint32_t kHeartbeatPeriodNs = 100U * 1000U * 1000U;  // see to_writer_qos()

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, separator);) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

const char* env(const char* name) {
  const char* value = std::getenv(name);
  return (value != nullptr && *value != '\0') ? value : nullptr;
}

Status read_domain_id(int* out) {
  const char* text = env("ROS_DOMAIN_ID");
  if (text == nullptr) return Status::ok();
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (*end != '\0' || value < 0 || value > kMaxDomainId) {
    return Status::error(std::string("ROS_DOMAIN_ID: '") + text + "' is not an integer in [0, " +
                         std::to_string(kMaxDomainId) + "]");
  }
  *out = static_cast<int>(value);
  return Status::ok();
}

bool localhost_only_from_environment() {
  const char* range = env("ROS_AUTOMATIC_DISCOVERY_RANGE");
  if (range != nullptr) return std::string(range) == "LOCALHOST";
  const char* localhost = env("ROS_LOCALHOST_ONLY");
  return localhost != nullptr && std::string(localhost) == "1";
}

Locator_t udp_peer(const std::string& address) {
  Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(locator, address);
  return locator;
}

std::shared_ptr<rtps::UDPv4TransportDescriptor> make_udp(const TransportOptions& options) {
  auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  udp->sendBufferSize = options.socket_buffer_bytes;
  udp->receiveBufferSize = options.socket_buffer_bytes;
  udp->maxInitialPeersRange = kInitialPeersRange;
  if (options.localhost_only) {
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
  } else {
    for (const auto& address : options.interfaces) udp->interfaceWhiteList.push_back(address);
  }
  return udp;
}

dds::DomainParticipantQos participant_qos(const ContextOptions& options) {
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  qos.name(options.participant_name);
  const TransportOptions& transport = options.transport;
  qos.transport().use_builtin_transports = false;
  qos.transport().send_socket_buffer_size = transport.socket_buffer_bytes;
  qos.transport().listen_socket_buffer_size = transport.socket_buffer_bytes;
  if (transport.kind != TransportKind::kUdp) {
    auto shm = std::make_shared<rtps::SharedMemTransportDescriptor>();
    shm->segment_size(transport.shm_segment_bytes);
    qos.transport().user_transports.push_back(shm);
  }
  if (transport.kind != TransportKind::kShm) {
    qos.transport().user_transports.push_back(make_udp(transport));
    auto& peers = qos.wire_protocol().builtin.initialPeersList;
    if (transport.localhost_only) peers.push_back(udp_peer("127.0.0.1"));
    for (const auto& address : transport.static_peers) peers.push_back(udp_peer(address));
  }
  // ROS 2 nodes look for the security enclave in the participant's USER_DATA.
  const std::string user_data = "enclave=/;";
  qos.user_data().data_vec(std::vector<eprosima::fastrtps::rtps::octet>(user_data.begin(),
                                                                        user_data.end()));
  return qos;
}

template <class EndpointQos>
void apply_profile(const QosProfile& profile, EndpointQos* qos) {
  qos->reliability().kind = profile.reliability == Reliability::kReliable
                                ? dds::RELIABLE_RELIABILITY_QOS
                                : dds::BEST_EFFORT_RELIABILITY_QOS;
  qos->durability().kind = profile.durability == Durability::kTransientLocal
                               ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                               : dds::VOLATILE_DURABILITY_QOS;
  qos->history().kind = profile.history == History::kKeepLast ? dds::KEEP_LAST_HISTORY_QOS
                                                              : dds::KEEP_ALL_HISTORY_QOS;
  qos->history().depth = static_cast<std::int32_t>(std::max<std::uint32_t>(profile.depth, 1));
  // Samples vary in size (images, clouds): let the payload pool grow, as rmw_fastrtps does.
  qos->endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  qos->data_sharing().off();
}

}  // namespace

Status parse_transport_kind(const std::string& text, TransportKind* out) {
  if (text == "shm+udp" || text == "default") *out = TransportKind::kShmAndUdp;
  else if (text == "udp") *out = TransportKind::kUdp;
  else if (text == "shm") *out = TransportKind::kShm;
  else return Status::error("transport '" + text + "' is not one of: shm+udp, udp, shm");
  return Status::ok();
}

const char* to_string(TransportKind kind) {
  switch (kind) {
    case TransportKind::kUdp: return "udp";
    case TransportKind::kShm: return "shm";
    default: return "shm+udp";
  }
}

Status ContextOptions::from_environment(ContextOptions* out) {
  if (Status status = read_domain_id(&out->domain_id); !status) return status;
  if (const char* kind = env("ENDOSCAN_TRANSPORT")) {
    if (Status status = parse_transport_kind(kind, &out->transport.kind); !status) {
      return Status::error("ENDOSCAN_TRANSPORT: " + status.message());
    }
  }
  out->transport.localhost_only = localhost_only_from_environment();
  if (const char* peers = env("ROS_STATIC_PEERS")) out->transport.static_peers = split(peers, ';');
  if (const char* ifs = env("ENDOSCAN_INTERFACES")) out->transport.interfaces = split(ifs, ',');
  return Status::ok();
}

Status Context::create(const ContextOptions& options, std::unique_ptr<Context>* out) {
  std::unique_ptr<Context> context(new Context(options));
  auto* factory = dds::DomainParticipantFactory::get_instance();
  context->participant_ = factory->create_participant(
      static_cast<dds::DomainId_t>(options.domain_id), participant_qos(options), options.listener,
      dds::StatusMask::none());
  if (context->participant_ == nullptr) {
    return Status::error("could not create a DDS participant on domain " +
                         std::to_string(options.domain_id) +
                         " (check ROS_DOMAIN_ID and that the network interfaces exist)");
  }
  context->publisher_ = context->participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  context->subscriber_ = context->participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (context->publisher_ == nullptr || context->subscriber_ == nullptr) {
    return Status::error("could not create the DDS publisher/subscriber");
  }
  logger("core")->debug("participant '{}' on domain {} ({}{})", options.participant_name,
                        options.domain_id, to_string(options.transport.kind),
                        options.transport.localhost_only ? ", localhost only" : "");
  *out = std::move(context);
  return Status::ok();
}

Context::~Context() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

std::shared_ptr<WireType> Context::wire_type(
    const std::string& dds_type, const std::shared_ptr<dds::TopicDataType>& typed) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& type = types_[dds_type];
  if (!type) {
    type = std::make_shared<WireType>(dds_type);
    if (typed) type->attach_typed(typed);
    // TypeSupport is a shared_ptr underneath: share ownership with our map.
    dds::TypeSupport support;
    static_cast<std::shared_ptr<dds::TopicDataType>&>(support) = type;
    support.register_type(participant_);
  } else if (typed) {
    type->attach_typed(typed);
  }
  return type;
}

Status Context::acquire_topic(const std::string& dds_topic, const std::string& dds_type,
                              dds::Topic** out) {
  std::lock_guard<std::mutex> lock(mutex_);
  dds::TopicDescription* existing = participant_->lookup_topicdescription(dds_topic);
  dds::Topic* topic = existing ? dynamic_cast<dds::Topic*>(existing) : nullptr;
  if (topic != nullptr && topic->get_type_name() != dds_type) {
    return Status::error("topic " + dds_topic + " is used with type " + topic->get_type_name() +
                         " in this process, not " + dds_type);
  }
  if (topic == nullptr) {
    topic = participant_->create_topic(dds_topic, dds_type, dds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) return Status::error("could not create topic " + dds_topic);
  }
  ++topic_users_[topic];
  *out = topic;
  return Status::ok();
}

void Context::release_topic(dds::Topic* topic) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topic_users_.find(topic);
  if (it == topic_users_.end() || --it->second > 0) return;
  topic_users_.erase(it);
  participant_->delete_topic(topic);
}

dds::DataWriterQos to_writer_qos(const QosProfile& qos) {
  dds::DataWriterQos writer = dds::DATAWRITER_QOS_DEFAULT;
  apply_profile(qos, &writer);
  writer.publish_mode().kind = dds::SYNCHRONOUS_PUBLISH_MODE;
  // A reliable sample whose packet was lost is resent once a heartbeat tells the reader it
  // is missing. Fast DDS's default period, 3 s, delayed 2 % of /mosaic/shift by up to 3.4 s on
  // the virtual LAN at 2 % loss, past the pose filter's 0.5 s window; 100 ms bounds that at the
  // cost of a few dozen bytes per writer and period. Heartbeats are not part of matching, so
  // ROS 2 peers with the default are unaffected.
  writer.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, kHeartbeatPeriodNs);
  return writer;
}

dds::DataReaderQos to_reader_qos(const QosProfile& qos) {
  dds::DataReaderQos reader = dds::DATAREADER_QOS_DEFAULT;
  apply_profile(qos, &reader);
  return reader;
}

}  // namespace endoscan::core
