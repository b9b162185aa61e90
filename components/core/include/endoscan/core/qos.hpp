#pragma once
/// @file qos.hpp
/// Quality of service, with ROS 2's presets, independent of the DDS implementation.

#include <cstdint>
#include <string>

namespace endoscan::core {

enum class Reliability { kReliable, kBestEffort };
enum class Durability { kVolatile, kTransientLocal };
enum class History { kKeepLast, kKeepAll };

/// The QoS of one publisher or subscription, in ROS 2's terms. The presets equal ROS 2's
/// (rmw/qos_profiles.h), so our endpoints match ROS 2 nodes that use the same preset.
/// A component picks a preset in code; users override it per topic with the parameters
/// `qos_overrides.<topic>.<publisher|subscription>.{reliability,durability,history,depth}`,
/// named as in ROS 2.
struct QosProfile {
  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kVolatile;
  History history = History::kKeepLast;
  std::uint32_t depth = 10;

  /// ROS 2 default: reliable, volatile, keep last 10.
  static QosProfile default_profile() { return {}; }
  /// ROS 2 sensor data: best effort, volatile, keep last 5.
  static QosProfile sensor_data() {
    return {Reliability::kBestEffort, Durability::kVolatile, History::kKeepLast, 5};
  }
  /// Latched state (camera_info, the surface, operating_state): reliable, transient local,
  /// keep last 1, so late joiners get the last value.
  static QosProfile latched() {
    return {Reliability::kReliable, Durability::kTransientLocal, History::kKeepLast, 1};
  }
  /// A command stream such as servo_cp: reliable, volatile, depth 1 (only the newest counts).
  static QosProfile command() {
    return {Reliability::kReliable, Durability::kVolatile, History::kKeepLast, 1};
  }
  /// Custom depth on top of a preset.
  QosProfile with_depth(std::uint32_t new_depth) const {
    QosProfile copy = *this;
    copy.depth = new_depth;
    return copy;
  }
  bool operator==(const QosProfile& other) const {
    return reliability == other.reliability && durability == other.durability &&
           history == other.history && depth == other.depth;
  }
};

const char* to_string(Reliability value);
const char* to_string(Durability value);
const char* to_string(History value);
/// Parse ROS 2's spellings ("reliable", "best_effort", "volatile", "transient_local",
/// "keep_last", "keep_all"); false if `text` is none of them.
bool parse(const std::string& text, Reliability* out);
bool parse(const std::string& text, Durability* out);
bool parse(const std::string& text, History* out);

/// "reliable, transient_local, keep_last 1"
std::string describe(const QosProfile& qos);

}  // namespace endoscan::core
