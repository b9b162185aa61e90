#pragma once
/// @file frame_client.hpp
/// TCP client of the endomicroscope frame server (components/sim/FRAME_SERVER.md): connects,
/// decodes, hands frames on, and keeps reconnecting with backoff while the server is away.

#include "endoscan/core/status.hpp"
#include "endoscan/pcle/frame_protocol.hpp"

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace endoscan::pcle {

/// Where to connect and how to behave when the server is not there.
struct FrameClientOptions {
  std::string host = "127.0.0.1";  ///< IPv4 address or host name of the frame server
  std::uint16_t port = 7100;       ///< its TCP port (the sim's scenarios serve on 7100)
  double reconnect_min_s = 0.1;    ///< first retry delay; doubles per failed attempt ...
  double reconnect_max_s = 2.0;    ///< ... up to this; back to the minimum after a connect
  double connect_timeout_s = 1.0;  ///< a connect() that hangs longer (a silent host) fails
  /// No byte for this long on an open connection counts as a lost server (a pulled cable
  /// never closes the socket); 0 waits for ever. At 80 Hz, 3 s is 240 missing frames.
  double idle_timeout_s = 3.0;
  std::size_t read_chunk_bytes = 1u << 16;  ///< one recv() at most; 64 KiB = a loopback segment
  FrameDecoderConfig decoder;               ///< limits against corrupt headers
};

/// What the error message of a bad option says; ok when the options can be used.
core::Status validate_frame_client_options(const FrameClientOptions& options);

/// A change of the connection, reported on the client's thread.
struct ConnectionEvent {
  enum class Kind { connected, connect_failed, lost };
  Kind kind = Kind::connected;
  std::string detail;       ///< why the attempt failed or the connection ended (empty: connected)
  double retry_in_s = 0.0;  ///< delay before the next attempt (connect_failed, lost)
};

/// Counters since construction; a consistent snapshot from stats().
struct FrameClientStats {
  std::uint64_t frames = 0;          ///< frames handed to the frame callback
  std::uint64_t bytes_received = 0;  ///< bytes read from all connections
  std::uint64_t sequence_gaps = 0;   ///< times `sequence` jumped by more than one within a connection
  std::uint64_t frames_missed = 0;   ///< frames those jumps skipped (the server dropped them for us)
  std::uint64_t decode_errors = 0;   ///< all DecodeErrors
  std::array<std::uint64_t, kDecodeErrorKinds> errors_by_kind{};  ///< indexed by DecodeError::Kind
  std::uint64_t bytes_skipped = 0;     ///< bytes thrown away to resynchronise
  std::uint64_t connections = 0;       ///< successful connects
  std::uint64_t connect_failures = 0;  ///< failed attempts
  std::uint64_t disconnects = 0;       ///< connections that ended (closed, reset, idle)
  bool connected = false;
};

/// A non-blocking, poll(2)-based TCP client of the endomicroscope frame server on its own
/// worker thread. It connects to host:port, feeds every byte to a FrameDecoder (which
/// rejects malformed frames and resynchronises) and calls the frame, error and connection
/// callbacks in stream order on that thread; they must be quick or the server drops frames
/// for this client (counted as sequence gaps). When the server is absent or goes away it
/// retries with exponential backoff (reconnect_min_s doubling to reconnect_max_s, reset by a
/// successful connect), for ever. The destructor (or stop()) wakes the thread through an
/// eventfd and joins it within one poll() round, even in the middle of a connect or a backoff.
class FrameClient {
 public:
  struct Callbacks {
    std::function<void(const Frame&)> on_frame;                   ///< every decoded frame
    std::function<void(const DecodeError&)> on_error;             ///< every malformed stretch
    std::function<void(const ConnectionEvent&)> on_connection;    ///< connect, failure, loss
  };

  /// Starts the worker thread. Throws std::invalid_argument on options that
  /// validate_frame_client_options() rejects and std::runtime_error if no eventfd is left.
  FrameClient(FrameClientOptions options, Callbacks callbacks);
  ~FrameClient();
  FrameClient(const FrameClient&) = delete;
  FrameClient& operator=(const FrameClient&) = delete;

  /// Closes the connection and joins the thread; idempotent. Not from inside a callback.
  void stop();
  FrameClientStats stats() const;
  const FrameClientOptions& options() const { return options_; }

 private:
  void run();
  core::Status connect_once(int* fd);
  core::Status wait_connected(int fd);
  std::string stream(int fd);
  core::Status read_available(int fd, FrameDecoder& decoder, bool* closed);
  void deliver(FrameDecoder& decoder);
  void count_frame(const FrameHeader& header);
  void count_error(const DecodeError& error);
  void report(const ConnectionEvent& event);
  bool wait_for_stop(double timeout_s) const;
  int to_poll_ms(double seconds) const;

  FrameClientOptions options_;
  Callbacks callbacks_;
  int wake_fd_ = -1;
  std::atomic<bool> stopping_{false};
  mutable std::mutex stats_mutex_;
  FrameClientStats stats_;
  std::optional<std::uint64_t> last_sequence_;  ///< worker thread only; reset per connection
  std::vector<std::uint8_t> chunk_;              ///< worker thread only: the recv() buffer
  std::thread worker_;
};

}  // namespace endoscan::pcle
