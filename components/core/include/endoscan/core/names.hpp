#pragma once
/// @file names.hpp
/// ROS 2 name mangling: ROS topic and type names as they appear on the DDS wire.

#include <optional>
#include <string>
#include <string_view>

namespace endoscan::core {

/// "/ns/name" -> "rt/ns/name". A relative name ("name") is taken from the root namespace.
std::string ros_topic_to_dds(std::string_view ros_topic);

/// "rt/ns/name" -> "/ns/name"; nullopt for DDS topics that are not ROS topics
/// (services, ROS-internal and foreign topics).
std::optional<std::string> dds_topic_to_ros(std::string_view dds_topic);

/// "pkg/msg/Type" -> "pkg::msg::dds_::Type_".
std::string ros_type_to_dds(std::string_view ros_type);

/// "pkg::msg::dds_::Type_" -> "pkg/msg/Type"; nullopt for non-ROS type names.
std::optional<std::string> dds_type_to_ros(std::string_view dds_type);

/// Empty when `ros_topic` is a valid absolute or relative ROS topic name, otherwise the
/// reason it is not (ROS 2 rules: [A-Za-z0-9_/], no "//", no trailing "/", no token that
/// starts with a digit).
std::string topic_name_error(std::string_view ros_topic);

}  // namespace endoscan::core
