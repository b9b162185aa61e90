#include "pcle_bridge_component.hpp"

#include <cstddef>
#include <string>

namespace endoscan::pcle {
namespace {

using Q = core::QosProfile;

std::string error_kinds(const FrameClientStats& now, const FrameClientStats& before) {
  std::string kinds;
  for (std::size_t k = 0; k < kDecodeErrorKinds; ++k) {
    const std::uint64_t n = now.errors_by_kind.at(k) - before.errors_by_kind.at(k);
    if (n == 0) continue;
    if (!kinds.empty()) kinds += ", ";
    kinds += std::string(decode_error_name(static_cast<DecodeError::Kind>(k))) + " " + std::to_string(n);
  }
  return kinds;
}

}  // namespace

core::Status frame_to_image_msg(const Frame& frame, const std::string& frame_id, sensor_msgs::msg::Image* msg) {
  const FrameHeader& h = frame.header;
  if (h.pixel_format != PixelFormat::mono8 && h.pixel_format != PixelFormat::mono16) {
    return core::Status::error("frame " + std::to_string(h.sequence) + ": pixel_format is neither mono8 nor mono16");
  }
  const std::size_t row_bytes = static_cast<std::size_t>(h.width) * bytes_per_pixel(h.pixel_format);
  if (h.height == 0 || row_bytes == 0 || frame.pixels.size() != row_bytes * h.height) {
    return core::Status::error("frame " + std::to_string(h.sequence) + ": " + std::to_string(frame.pixels.size()) +
                               " pixel bytes do not match its " + std::to_string(h.width) + "x" +
                               std::to_string(h.height) + " header");
  }
  msg->header().stamp(core::to_time_msg(h.timestamp_ns));
  msg->header().frame_id(frame_id);
  msg->encoding(h.pixel_format == PixelFormat::mono8 ? "mono8" : "mono16");
  msg->height(h.height);
  msg->width(h.width);
  msg->step(static_cast<std::uint32_t>(row_bytes));
  msg->is_bigendian(0);  // mono16 stays little-endian, as on the wire
  msg->data().assign(frame.pixels.begin(), frame.pixels.end());
  return core::Status::ok();
}

PcleBridgeComponent::PcleBridgeComponent(core::Node& node, const core::Params& params)
    : node_(node), last_summary_(std::chrono::steady_clock::now()) {
  FrameClientOptions options = declare_options(params);
  image_pub_ = node.create_publisher<sensor_msgs::msg::Image>("/pcle/image", Q::sensor_data());
  stats_timer_ = node.create_timer(stats_period_s_, [this] { log_summary(); });
  FrameClient::Callbacks callbacks;
  callbacks.on_frame = [this](const Frame& frame) { on_frame(frame); };
  callbacks.on_error = [this](const DecodeError& error) { on_error(error); };
  callbacks.on_connection = [this](const ConnectionEvent& event) { on_connection(event); };
  node.log().info("connecting to the endomicroscope frame server on {}", server());
  client_ = std::make_unique<FrameClient>(std::move(options), std::move(callbacks));
}

PcleBridgeComponent::~PcleBridgeComponent() { client_.reset(); }

FrameClientOptions PcleBridgeComponent::declare_options(const core::Params& params) {
  FrameClientOptions o;
  host_ = params.declare("host", o.host, "Frame server's IPv4 address or host name (the endomicroscope PC, or the sim)");
  port_ = params.declare("port", static_cast<int>(o.port), "Frame server's TCP port", core::Range{1, 65535});
  frame_id_ = params.declare("frame_id", "pcle", "frame_id of the published images");
  o.reconnect_min_s = params.declare("reconnect_min_s", o.reconnect_min_s,
                                     "First retry delay after a failed connect or a lost server, s", core::Range{0.001, 60.0});
  o.reconnect_max_s = params.declare("reconnect_max_s", o.reconnect_max_s,
                                     "The retry delay doubles up to this, s", core::Range{0.001, 600.0});
  o.idle_timeout_s = params.declare("idle_timeout_s", o.idle_timeout_s,
                                    "No byte for this long counts as a lost server (0 = never), s", core::Range{0.0, 3600.0});
  stats_period_s_ = params.declare("stats_period_s", stats_period_s_,
                                   "Period of the one-line summary (frames, rate, gaps, errors), s", core::Range{0.1, 3600.0});
  reconnect_max_s_ = o.reconnect_max_s;
  o.host = host_;
  o.port = static_cast<std::uint16_t>(port_);
  if (o.reconnect_min_s > o.reconnect_max_s) {
    throw core::ParameterError(params.node_name() + ": reconnect_min_s: must not exceed reconnect_max_s");
  }
  if (core::Status valid = validate_frame_client_options(o); !valid) {
    throw core::ParameterError(params.node_name() + ": " + valid.message());
  }
  return o;
}

std::string PcleBridgeComponent::server() const { return host_ + ":" + std::to_string(port_); }

void PcleBridgeComponent::on_frame(const Frame& frame) {
  if (core::Status s = frame_to_image_msg(frame, frame_id_, &message_); !s) {
    ++publish_failures_;
    node_.log().debug("frame not published: {}", s.message());
    return;
  }
  if (!image_pub_->publish(message_)) ++publish_failures_;
}

void PcleBridgeComponent::on_error(const DecodeError& error) {
  {
    std::lock_guard<std::mutex> lock(last_error_mutex_);
    last_error_ = error.message;
  }
  if (first_error_logged_.exchange(true)) return;
  node_.log().warn("malformed frame stream from {} at byte {}: {} ({}, {} bytes skipped); resynchronised at the "
                   "next frame; further errors are summed up every {} s",
                   server(), error.stream_offset, error.message, decode_error_name(error.kind), error.skipped_bytes,
                   stats_period_s_);
}

void PcleBridgeComponent::on_connection(const ConnectionEvent& event) {
  if (event.kind == ConnectionEvent::Kind::connected) {
    node_.log().info("connected to the frame server on {}", server());
    outage_warned_ = false;
    return;
  }
  if (outage_warned_) {
    node_.log().debug("frame server {}: {}; retrying in {:.2f} s", server(), event.detail, event.retry_in_s);
    return;
  }
  outage_warned_ = true;
  const char* what = event.kind == ConnectionEvent::Kind::lost ? "lost the frame server" : "cannot connect to the frame server";
  node_.log().warn("{} on {} ({}); is the endomicroscope's frame server / the sim running on {}? retrying with "
                   "backoff up to every {:.1f} s, quietly until it is back",
                   what, server(), event.detail, server(), reconnect_max_s_);
}

void PcleBridgeComponent::log_summary() {
  const FrameClientStats now = client_->stats();
  const auto time = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(time - last_summary_).count();
  const std::uint64_t frames = now.frames - last_stats_.frames;
  if (now.connected || frames > 0) {
    node_.log().info("{} frames in {:.1f} s ({:.1f} Hz) from {}; totals: {} frames, {} sequence gaps ({} frames "
                     "missed), {} decode errors, {} not published",
                     frames, elapsed_s, elapsed_s > 0.0 ? static_cast<double>(frames) / elapsed_s : 0.0, server(),
                     now.frames, now.sequence_gaps, now.frames_missed, now.decode_errors, publish_failures_.load());
  } else {
    node_.log().info("not connected to the frame server on {}: {} failed attempts so far, still retrying", server(),
                     now.connect_failures);
  }
  log_new_errors(now);
  last_stats_ = now;
  last_summary_ = time;
}

void PcleBridgeComponent::log_new_errors(const FrameClientStats& now) {
  const std::uint64_t errors = now.decode_errors - last_stats_.decode_errors;
  if (errors == 0) return;
  std::string newest;
  {
    std::lock_guard<std::mutex> lock(last_error_mutex_);
    newest = last_error_;
  }
  node_.log().warn("{} malformed stretches in the frame stream in the last period ({}), {} bytes skipped; newest: {}",
                   errors, error_kinds(now, last_stats_), now.bytes_skipped - last_stats_.bytes_skipped, newest);
}

}  // namespace endoscan::pcle
