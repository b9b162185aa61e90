#pragma once
/// @file graph.hpp
/// What discovery has seen: topics, their types and their endpoints' QoS.

#include "endoscan/core/qos.hpp"

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace endoscan::core {

/// One remote (or local) writer or reader as discovery reports it.
struct EndpointInfo {
  std::string ros_topic;  ///< "/name", or the raw DDS name for non-ROS topics
  std::string ros_type;   ///< "pkg/msg/Type", or the raw DDS type name
  bool is_publisher = false;
  QosProfile qos;
};

/// Collects DDS discovery events into a ROS-style view of the graph, as `ros2 topic list`
/// shows it. Install it through ContextOptions::listener so no early event is missed.
class GraphWatcher : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;

  /// ROS topic -> its types (more than one means a misconfiguration somewhere).
  std::map<std::string, std::set<std::string>> topics(bool include_non_ros = false) const;
  std::vector<EndpointInfo> endpoints(const std::string& ros_topic) const;

 private:
  void update(const std::string& guid, bool removed, EndpointInfo info);

  mutable std::mutex mutex_;
  std::map<std::string, EndpointInfo> endpoints_;  ///< by GUID
};

/// The request that every one of `offers` matches, as `ros2 topic echo` and rosbag2 choose it:
/// reliable only if all offer reliable, transient local only if all do; `base`'s history and
/// depth are kept. With no offers, `base` as it is.
QosProfile request_matching_all(const std::vector<QosProfile>& offers,
                                QosProfile base = QosProfile::default_profile());

}  // namespace endoscan::core
