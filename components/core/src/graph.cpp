#include "endoscan/core/graph.hpp"

#include "endoscan/core/names.hpp"

#include <algorithm>
#include <sstream>

namespace endoscan::core {

namespace rtps = eprosima::fastrtps::rtps;
namespace dds = eprosima::fastdds::dds;

namespace {

template <class RtpsQos>
QosProfile to_profile(const RtpsQos& qos) {
  QosProfile profile;
  profile.reliability = qos.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS
                            ? Reliability::kReliable
                            : Reliability::kBestEffort;
  profile.durability = qos.m_durability.kind == dds::VOLATILE_DURABILITY_QOS
                           ? Durability::kVolatile
                           : Durability::kTransientLocal;
  return profile;
}

template <class ProxyData>
EndpointInfo to_endpoint(const ProxyData& data, bool is_publisher) {
  EndpointInfo info;
  const std::string topic = data.topicName().to_string();
  const std::string type = data.typeName().to_string();
  info.ros_topic = dds_topic_to_ros(topic).value_or(topic);
  info.ros_type = dds_type_to_ros(type).value_or(type);
  info.is_publisher = is_publisher;
  info.qos = to_profile(data.m_qos);
  return info;
}

std::string guid_text(const rtps::GUID_t& guid) {
  std::ostringstream out;
  out << guid;
  return out.str();
}

}  // namespace

void GraphWatcher::on_publisher_discovery(dds::DomainParticipant* /*participant*/,
                                          rtps::WriterDiscoveryInfo&& info) {
  update(guid_text(info.info.guid()), info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER,
         to_endpoint(info.info, true));
}

void GraphWatcher::on_subscriber_discovery(dds::DomainParticipant* /*participant*/,
                                           rtps::ReaderDiscoveryInfo&& info) {
  update(guid_text(info.info.guid()), info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER,
         to_endpoint(info.info, false));
}

void GraphWatcher::update(const std::string& guid, bool removed, EndpointInfo info) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (removed) {
    endpoints_.erase(guid);
  } else {
    endpoints_[guid] = std::move(info);
  }
}

std::map<std::string, std::set<std::string>> GraphWatcher::topics(bool include_non_ros) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<std::string, std::set<std::string>> result;
  for (const auto& entry : endpoints_) {
    const EndpointInfo& info = entry.second;
    if (!include_non_ros && info.ros_topic.front() != '/') continue;
    result[info.ros_topic].insert(info.ros_type);
  }
  return result;
}

std::vector<EndpointInfo> GraphWatcher::endpoints(const std::string& ros_topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<EndpointInfo> result;
  for (const auto& entry : endpoints_) {
    if (entry.second.ros_topic == ros_topic) result.push_back(entry.second);
  }
  return result;
}

QosProfile request_matching_all(const std::vector<QosProfile>& offers, QosProfile base) {
  if (offers.empty()) return base;
  const auto all = [&](auto predicate) { return std::all_of(offers.begin(), offers.end(), predicate); };
  base.reliability = all([](const QosProfile& q) { return q.reliability == Reliability::kReliable; })
                         ? Reliability::kReliable
                         : Reliability::kBestEffort;
  base.durability = all([](const QosProfile& q) { return q.durability == Durability::kTransientLocal; })
                        ? Durability::kTransientLocal
                        : Durability::kVolatile;
  return base;
}

}  // namespace endoscan::core
