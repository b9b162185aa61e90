#pragma once
/// @file offered_qos.hpp
/// The `offered_qos_profiles` channel metadata of rosbag2's MCAP files, written and read.

#include "endoscan/core/qos.hpp"
#include "endoscan/core/status.hpp"

#include <string>
#include <vector>

namespace endoscan::bag {

/// The YAML list rosbag2 (bag version 9, Jazzy) writes: one entry per publisher with history,
/// depth, reliability, durability, deadline, lifespan, liveliness, liveliness_lease_duration
/// and avoid_ros_namespace_conventions; policies as strings, durations as {sec, nsec},
/// infinite durations as ROS 2's RMW_DURATION_INFINITE. Discovery does not carry a writer's
/// history, so it is written "unknown" with depth 0, as rosbag2 records it from discovery.
std::string offered_qos_yaml(const std::vector<core::QosProfile>& offers);

/// Reads that list back: strings (version 9) or the integers of older bags. Fields we do not
/// model (deadline, lifespan, liveliness) are accepted and ignored. An unknown history
/// becomes keep-last with depth 10 (1 when transient local, for latched topics). Errors name
/// the field.
core::Status parse_offered_qos(const std::string& yaml, std::vector<core::QosProfile>* offers);

/// The QoS a player offers for recorded offers: core::request_matching_all() (so that every
/// original subscriber matches, as ros2 bag play), keeping one sample when latched.
core::QosProfile playback_qos(const std::vector<core::QosProfile>& offers);

}  // namespace endoscan::bag
