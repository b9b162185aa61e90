#include "offered_qos.hpp"

#include "endoscan/core/graph.hpp"

#include <yaml-cpp/yaml.h>

#include <sstream>

namespace endoscan::bag {
namespace {

// ROS 2's RMW_DURATION_INFINITE, {INT64_MAX / 1e9 s, the rest in ns}.
constexpr const char* kInfinite = "\n    sec: 9223372036\n    nsec: 854775807";
constexpr std::uint32_t kUnknownHistoryDepth = 10;

// rmw's enums, for bags older than version 9 that stored them as integers.
bool policy_from_int(const std::string& field, int value, core::QosProfile* qos) {
  if (field == "reliability") {
    if (value == 1) qos->reliability = core::Reliability::kReliable;
    else if (value == 2) qos->reliability = core::Reliability::kBestEffort;
    return value >= 0 && value <= 4;
  }
  if (field == "durability") {
    if (value == 1) qos->durability = core::Durability::kTransientLocal;
    else if (value == 2) qos->durability = core::Durability::kVolatile;
    return value >= 0 && value <= 4;
  }
  if (value == 2) qos->history = core::History::kKeepAll;
  return value >= 0 && value <= 3;
}

bool read_policy(const YAML::Node& entry, const std::string& field, core::QosProfile* qos) {
  const YAML::Node node = entry[field];
  if (!node) return true;
  int number = 0;
  if (YAML::convert<int>::decode(node, number)) return policy_from_int(field, number, qos);
  const std::string text = node.as<std::string>();
  if (text == "system_default" || text == "unknown" || text == "best_available") return true;
  if (field == "reliability") return core::parse(text, &qos->reliability);
  if (field == "durability") return core::parse(text, &qos->durability);
  return core::parse(text, &qos->history);
}

}  // namespace

std::string offered_qos_yaml(const std::vector<core::QosProfile>& offers) {
  std::ostringstream out;
  for (const core::QosProfile& qos : offers) {
    out << "- history: unknown\n  depth: 0\n"
        << "  reliability: " << core::to_string(qos.reliability) << "\n"
        << "  durability: " << core::to_string(qos.durability) << "\n"
        << "  deadline:" << kInfinite << "\n  lifespan:" << kInfinite << "\n"
        << "  liveliness: automatic\n  liveliness_lease_duration:" << kInfinite << "\n"
        << "  avoid_ros_namespace_conventions: false\n";
  }
  return out.str();
}

core::Status parse_offered_qos(const std::string& yaml, std::vector<core::QosProfile>* offers) {
  offers->clear();
  if (yaml.empty()) return core::Status::ok();
  try {
    const YAML::Node list = YAML::Load(yaml);
    if (!list.IsSequence()) return core::Status::error("offered_qos_profiles is not a YAML list");
    for (const YAML::Node& entry : list) {
      core::QosProfile qos;
      qos.history = core::History::kKeepLast;
      qos.depth = 0;
      for (const char* field : {"history", "reliability", "durability"}) {
        if (!read_policy(entry, field, &qos)) {
          return core::Status::error(std::string("offered_qos_profiles: bad ") + field);
        }
      }
      if (entry["depth"]) qos.depth = entry["depth"].as<std::uint32_t>();
      if (qos.history == core::History::kKeepLast && qos.depth == 0) {
        qos.depth = qos.durability == core::Durability::kTransientLocal ? 1 : kUnknownHistoryDepth;
      }
      offers->push_back(qos);
    }
  } catch (const YAML::Exception& error) {
    return core::Status::error(std::string("offered_qos_profiles: ") + error.what());
  }
  return core::Status::ok();
}

core::QosProfile playback_qos(const std::vector<core::QosProfile>& offers) {
  core::QosProfile qos = core::request_matching_all(offers);
  if (qos.durability == core::Durability::kTransientLocal) qos.depth = 1;
  return qos;
}

}  // namespace endoscan::bag
