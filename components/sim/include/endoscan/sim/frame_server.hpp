#pragma once
/// @file frame_server.hpp
/// TCP frame server of the simulated endomicroscope: every connected client receives every
/// published frame in the framing of frame_protocol.hpp, unless it is too slow to keep up.

#include <opencv2/core.hpp>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace endoscan::sim {

struct FrameServerConfig {
  std::string bind_address = "127.0.0.1";  ///< IPv4 address to listen on
  std::uint16_t port = 0;                  ///< 0 = an ephemeral port, see FrameServer::port()
  int max_clients = 8;                     ///< further connections are accepted and closed
  std::size_t send_queue_frames = 4;       ///< per client, waiting behind the one being sent;
                                           ///< when full the oldest waiting frame is dropped
  std::size_t max_input_bytes = 4096;      ///< clients should send nothing; past this in total
                                           ///< a client is dropped as flooding
  int send_buffer_bytes = 0;               ///< SO_SNDBUF per client socket, 0 = OS default,
                                           ///< else >= 65536 (smaller stalls on delayed ACKs)
  int poll_timeout_ms = 50;                ///< I/O thread wake-up period, bounds stop() latency
};

struct FrameServerStats {
  std::uint64_t frames_published = 0;
  std::uint64_t frames_sent = 0;           ///< complete frames written, summed over clients
  std::uint64_t frames_dropped = 0;        ///< dropped for slow clients, summed over clients
  std::uint64_t bytes_sent = 0;
  std::uint64_t clients_accepted = 0;
  std::uint64_t clients_rejected = 0;      ///< over max_clients
  std::uint64_t clients_disconnected = 0;  ///< closed or reset by the peer
  std::uint64_t clients_flooding = 0;      ///< dropped for sending too much
  std::size_t clients_connected = 0;
};

struct FrameServerClientStats {
  std::uint64_t id = 0;          ///< accept order, from 1
  std::uint16_t peer_port = 0;   ///< the client's local port (to tell test clients apart)
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;
  std::uint64_t bytes_sent = 0;
  std::size_t frames_queued = 0;
};

/// Serves encoded frames to any number of TCP clients from one I/O thread (poll(2) over
/// non-blocking sockets). publish() only queues a shared, immutable buffer per client and
/// wakes the thread, so it never waits for the network. Each client has a bounded queue: a
/// client that reads too slowly loses its oldest waiting frames (counted), never a frame
/// it has started to receive, so its stream stays well formed and nobody else waits for it.
/// A client that resets or closes is removed; one that sends more than max_input_bytes is
/// dropped; sends use MSG_NOSIGNAL, so a vanished peer cannot raise SIGPIPE. A client joins
/// at the next frame boundary. stop() (or the destructor) closes every socket and joins.
class FrameServer {
 public:
  /// Binds and listens, then starts the I/O thread. Throws std::invalid_argument on a bad
  /// config and std::runtime_error (with errno text) when the socket cannot be set up.
  explicit FrameServer(const FrameServerConfig& config = {});
  ~FrameServer();
  FrameServer(const FrameServer&) = delete;
  FrameServer& operator=(const FrameServer&) = delete;

  std::uint16_t port() const { return port_; }

  /// Queues one frame (header + payload as encode_frame() makes it) for every client.
  void publish(const std::shared_ptr<const std::vector<std::uint8_t>>& encoded_frame);
  /// Encodes a CV_8UC1 / CV_16UC1 image and queues it.
  void publish(const cv::Mat& image, std::uint64_t sequence, std::int64_t timestamp_ns);

  void stop();
  FrameServerStats stats() const;
  std::vector<FrameServerClientStats> clients() const;

  struct Client;  // in frame_server.cpp

 private:
  void run();
  void accept_clients();
  void service(Client& client, short revents);
  bool read_input(Client& client);
  bool write_output(Client& client);
  void remove_client(Client& client, std::uint64_t FrameServerStats::*reason);
  void close_all();
  void wake();  ///< with mutex_ held

  FrameServerConfig config_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stopping_{false};
  mutable std::mutex mutex_;  ///< guards clients_' queues and membership, and stats_
  std::vector<std::shared_ptr<Client>> clients_;
  FrameServerStats stats_;
  std::uint64_t next_client_id_ = 1;
  std::thread thread_;
};

}  // namespace endoscan::sim
