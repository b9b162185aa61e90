#pragma once
/// @file bag_player.hpp
/// Republishes an MCAP recording with its timing: what `endoscan play` runs.

#include "endoscan/bag/mcap_reader.hpp"
#include "endoscan/core/node.hpp"
#include "endoscan/core/status.hpp"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace endoscan::bag {

/// How to play; the defaults replay the whole file once in real time.
struct PlayOptions {
  double rate = 1.0;              ///< 2 = twice as fast
  bool loop = false;              ///< start again at the end, until stopped
  std::vector<std::string> topics;  ///< only these (empty: every topic)
  double start_s = 0.0;           ///< skip this much of the recording's beginning
  double duration_s = 0.0;        ///< play this much of it (0: to the end)
  /// Publish /clock from the recording's log times (when it has no /clock of its own), so
  /// components with use_sim_time follow the recording, at `rate` too.
  bool publish_clock = true;
  double clock_rate_hz = 100.0;
  /// Wait after creating the publishers, so that discovery matches the subscribers before
  /// the first message (ros2 bag play's --delay).
  double delay_s = 1.0;
  /// Messages are published in log-time order; a recording's file order can be off by the
  /// time two topics' callbacks took, so this much is read ahead and sorted.
  double reorder_window_s = 0.5;
};

/// What a play() did.
struct PlayReport {
  std::uint64_t published = 0;
  std::map<std::string, std::uint64_t> per_topic;
  double recording_span_s = 0.0;  ///< log time from the first to the last message played
  bool stopped = false;           ///< by stop(), before the end
  std::string damage;             ///< the file ended early: why (what was there was played)
};

/// Creates one raw publisher per recorded channel (the type from the channel's schema, the
/// QoS adapted to the recorded publishers' offers) and publishes each message's recorded
/// bytes at its log time, scaled by `rate`. Before anything is published every channel to
/// play is checked: a channel that is not CDR with a parseable `ros2msg` schema is an error
/// naming it, so a file of unknown types is refused instead of flooding the graph with bytes
/// nobody can decode. A file cut off by a killed recorder is played as far as it goes, then
/// play() returns ok with `damage` set. Thread-safe stop(): play() runs on the caller's
/// thread and returns soon after.
class BagPlayer {
 public:
  BagPlayer(core::Node& node, PlayOptions options);

  core::Status play(const std::string& path, PlayReport* report);
  void stop();

 private:
  struct Channel {
    std::string topic;
    std::shared_ptr<core::RawPublisher> publisher;
  };
  struct Pending {
    std::uint64_t log_time_ns;
    std::uint64_t order;  ///< file order, to keep equal times stable
    std::uint16_t channel_id;
    core::RawMessage raw;  ///< the recorded bytes, copied once from the reader's buffer
    bool operator>(const Pending& other) const {
      return log_time_ns != other.log_time_ns ? log_time_ns > other.log_time_ns : order > other.order;
    }
  };

  core::Status check_options() const;
  core::Status open_channels(const McapReader& reader);
  bool selected(const std::string& topic) const;
  core::Status play_once(const std::string& path, PlayReport* report);
  bool wait_until(std::int64_t steady_deadline_ns);
  void publish_clock_until(std::uint64_t log_time_ns, std::int64_t steady_deadline_ns);
  /// /clock at `clock_ns`, if the player publishes it and that is later than the last.
  void publish_clock(std::uint64_t clock_ns);
  void publish(const Pending& message, PlayReport* report);

  core::Node& node_;
  PlayOptions options_;
  std::map<std::uint16_t, Channel> channels_;
  std::shared_ptr<core::Publisher<rosgraph_msgs::msg::Clock>> clock_;
  std::uint64_t clock_last_ns_ = 0;
  // Playback time base: steady time of the window's first message, and its log time.
  std::int64_t steady_origin_ns_ = 0;
  std::uint64_t log_origin_ns_ = 0;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
};

}  // namespace endoscan::bag
