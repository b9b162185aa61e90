#pragma once
/// @file pcle_bridge_component.hpp
/// The `pcle_bridge` component: the endomicroscope's frame server -> /pcle/image.

#include "endoscan/core/component.hpp"
#include "endoscan/pcle/frame_client.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

namespace endoscan::pcle {

/// Publishes every frame of the endomicroscope's TCP frame server (the real line-scanning
/// endomicroscope or the sim's, FRAME_SERVER.md) as sensor_msgs/Image on /pcle/image with
/// sensor-data QoS: mono8 frames as mono8, mono16 as mono16 (little-endian), stamped with
/// the frame's exposure-midpoint timestamp_ns, at the source rate (80 Hz). FrameClient does
/// the I/O on its own thread and this component publishes from there, so a frame is one
/// copy and no executor hop from the socket to DDS. Malformed stretches of the stream are
/// skipped by the decoder's resynchronisation; the first one is a warning, later ones are
/// summed up once per stats period. A missing or vanished server is one warning (what to
/// check) and quiet retries with backoff until it is back.
class PcleBridgeComponent : public core::Component {
 public:
  PcleBridgeComponent(core::Node& node, const core::Params& params);
  ~PcleBridgeComponent() override;
  PcleBridgeComponent(const PcleBridgeComponent&) = delete;
  PcleBridgeComponent& operator=(const PcleBridgeComponent&) = delete;

 private:
  FrameClientOptions declare_options(const core::Params& params);
  void on_frame(const Frame& frame);
  void on_error(const DecodeError& error);
  void on_connection(const ConnectionEvent& event);
  void log_summary();
  void log_new_errors(const FrameClientStats& now);
  std::string server() const;

  core::Node& node_;
  std::string frame_id_;
  double stats_period_s_ = 10.0;
  std::string host_;
  int port_ = 0;
  double reconnect_max_s_ = 0.0;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::Image>> image_pub_;
  std::shared_ptr<core::Timer> stats_timer_;
  sensor_msgs::msg::Image message_;          ///< client thread only: reused, no per-frame allocation
  bool outage_warned_ = false;               ///< client thread only: one warning per outage
  std::atomic<bool> first_error_logged_{false};
  std::atomic<std::uint64_t> publish_failures_{0};
  mutable std::mutex last_error_mutex_;
  std::string last_error_;                   ///< the newest DecodeError's message
  FrameClientStats last_stats_;              ///< executor thread only: at the previous summary
  std::chrono::steady_clock::time_point last_summary_;
  std::unique_ptr<FrameClient> client_;      ///< last: stopped first, before what it calls
};

/// A decoded frame as sensor_msgs/Image (mono8, or mono16 little-endian), stamped with the
/// frame's timestamp_ns. Fails, naming the problem, on a frame whose pixels do not match its
/// header. Reuses `msg`'s buffer.
core::Status frame_to_image_msg(const Frame& frame, const std::string& frame_id, sensor_msgs::msg::Image* msg);

}  // namespace endoscan::pcle
