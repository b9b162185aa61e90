#include "endoscan/core/names.hpp"

#include <cctype>

namespace endoscan::core {
namespace {
constexpr std::string_view kTopicPrefix = "rt/";
constexpr std::string_view kDdsInfix = "::dds_::";

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}
}  // namespace

std::string ros_topic_to_dds(std::string_view ros_topic) {
  if (starts_with(ros_topic, "/")) ros_topic.remove_prefix(1);
  return std::string(kTopicPrefix) + std::string(ros_topic);
}

std::optional<std::string> dds_topic_to_ros(std::string_view dds_topic) {
  if (!starts_with(dds_topic, kTopicPrefix)) return std::nullopt;
  return "/" + std::string(dds_topic.substr(kTopicPrefix.size()));
}

std::string ros_type_to_dds(std::string_view ros_type) {
  const auto last_slash = ros_type.rfind('/');
  if (last_slash == std::string_view::npos) return std::string(ros_type);
  std::string scope(ros_type.substr(0, last_slash));
  for (std::size_t pos = scope.find('/'); pos != std::string::npos; pos = scope.find('/', pos)) {
    scope.replace(pos, 1, "::");
  }
  return scope + std::string(kDdsInfix) + std::string(ros_type.substr(last_slash + 1)) + "_";
}

std::optional<std::string> dds_type_to_ros(std::string_view dds_type) {
  const auto infix = dds_type.rfind(kDdsInfix);
  if (infix == std::string_view::npos || dds_type.empty() || dds_type.back() != '_') {
    return std::nullopt;
  }
  std::string scope(dds_type.substr(0, infix));
  for (std::size_t pos = scope.find("::"); pos != std::string::npos; pos = scope.find("::", pos)) {
    scope.replace(pos, 2, "/");
  }
  const auto name = dds_type.substr(infix + kDdsInfix.size());
  return scope + "/" + std::string(name.substr(0, name.size() - 1));
}

std::string topic_name_error(std::string_view ros_topic) {
  if (ros_topic.empty()) return "topic name is empty";
  if (ros_topic.size() > 1 && ros_topic.back() == '/') return "topic name ends with '/'";
  if (ros_topic.find("//") != std::string_view::npos) return "topic name contains '//'";
  bool token_start = true;
  for (const char c : ros_topic) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '/';
    if (!ok) return std::string("topic name contains '") + c + "'";
    if (token_start && std::isdigit(static_cast<unsigned char>(c)) != 0) {
      return "a topic name token starts with a digit";
    }
    token_start = (c == '/');
  }
  return {};
}

}  // namespace endoscan::core
