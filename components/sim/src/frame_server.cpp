#include "endoscan/sim/frame_server.hpp"

#include "endoscan/sim/frame_protocol.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <stdexcept>

namespace endoscan::sim {
namespace {

constexpr int kListenBacklog = 16;
constexpr std::size_t kReadChunk = 4096;

std::runtime_error socket_error(const std::string& what) {
  return std::runtime_error("FrameServer: " + what + ": " + std::strerror(errno));
}

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("FrameServerConfig." + field + ": " + why);
}

sockaddr_in make_address(const FrameServerConfig& c) {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(c.port);
  require(inet_pton(AF_INET, c.bind_address.c_str(), &address.sin_addr) == 1, "bind_address",
          "'" + c.bind_address + "' is not an IPv4 address");
  return address;
}

void validate(const FrameServerConfig& c) {
  require(c.max_clients >= 1 && c.max_clients <= 1024, "max_clients", "must be in [1, 1024]");
  require(c.send_queue_frames >= 1 && c.send_queue_frames <= 1024, "send_queue_frames", "must be in [1, 1024]");
  // One ~64 KiB loopback segment in flight waits out the receiver's delayed ACK (40 ms).
  require(c.send_buffer_bytes == 0 || c.send_buffer_bytes >= 65536, "send_buffer_bytes",
          "must be 0 (OS default) or >= 65536");
  require(c.poll_timeout_ms >= 1 && c.poll_timeout_ms <= 1000, "poll_timeout_ms", "must be in [1, 1000]");
}

void configure_client_socket(int fd, int send_buffer_bytes) {
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (send_buffer_bytes > 0) {
    setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &send_buffer_bytes, sizeof send_buffer_bytes);
  }
}

std::uint16_t local_port(int fd, bool peer) {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  const int rc = peer ? getpeername(fd, reinterpret_cast<sockaddr*>(&address), &length)
                      : getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  return rc == 0 ? ntohs(address.sin_port) : 0;
}

}  // namespace

struct FrameServer::Client {
  int fd = -1;
  std::uint64_t id = 0;
  std::uint16_t peer_port = 0;
  std::deque<std::shared_ptr<const std::vector<std::uint8_t>>> waiting;  // mutex_
  std::uint64_t frames_sent = 0, frames_dropped = 0, bytes_sent = 0;     // mutex_
  // I/O thread only:
  std::shared_ptr<const std::vector<std::uint8_t>> current;
  std::size_t offset = 0;
  std::size_t input_bytes = 0;
};

FrameServer::FrameServer(const FrameServerConfig& config) : config_(config) {
  validate(config);
  const sockaddr_in address = make_address(config);
  listen_fd_ = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw socket_error("socket");
  const int one = 1;
  setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (bind(listen_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
      listen(listen_fd_, kListenBacklog) != 0) {
    const auto error = socket_error("bind/listen " + config.bind_address + ":" + std::to_string(config.port));
    close_all();
    throw error;
  }
  port_ = local_port(listen_fd_, false);
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) {
    const auto error = socket_error("eventfd");
    close_all();
    throw error;
  }
  thread_ = std::thread([this] { run(); });
}

FrameServer::~FrameServer() { stop(); }

void FrameServer::stop() {
  stopping_ = true;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    wake();
  }
  if (thread_.joinable()) thread_.join();
  close_all();
}

void FrameServer::close_all() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& client : clients_) close(client->fd);
  clients_.clear();
  stats_.clients_connected = 0;
  for (int* fd : {&listen_fd_, &wake_fd_}) {
    if (*fd >= 0) close(*fd);
    *fd = -1;
  }
}

void FrameServer::publish(const std::shared_ptr<const std::vector<std::uint8_t>>& frame) {
  if (!frame || frame->size() < kFrameHeaderBytes) {
    throw std::invalid_argument("FrameServer::publish: not an encoded frame");
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.frames_published;
    for (const auto& client : clients_) {
      if (client->waiting.size() >= config_.send_queue_frames) {
        client->waiting.pop_front();  // never the frame in flight: the stream stays framed
        ++client->frames_dropped;
        ++stats_.frames_dropped;
      }
      client->waiting.push_back(frame);
    }
    wake();  // under the lock: stop() cannot close the eventfd in between
  }
}

void FrameServer::wake() {
  if (wake_fd_ < 0) return;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = write(wake_fd_, &one, sizeof one);
}

void FrameServer::publish(const cv::Mat& image, std::uint64_t sequence, std::int64_t timestamp_ns) {
  publish(std::make_shared<const std::vector<std::uint8_t>>(encode_frame(image, sequence, timestamp_ns)));
}

FrameServerStats FrameServer::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  FrameServerStats s = stats_;
  s.clients_connected = clients_.size();
  return s;
}

std::vector<FrameServerClientStats> FrameServer::clients() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<FrameServerClientStats> out;
  for (const auto& c : clients_) {
    out.push_back({c->id, c->peer_port, c->frames_sent, c->frames_dropped, c->bytes_sent, c->waiting.size()});
  }
  return out;
}

void FrameServer::run() {
  std::vector<pollfd> fds;
  std::vector<std::shared_ptr<Client>> polled;
  while (!stopping_) {
    fds.assign({{listen_fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}});
    {
      std::lock_guard<std::mutex> lock(mutex_);
      polled = clients_;
      for (const auto& c : polled) {
        const bool has_output = c->current || !c->waiting.empty();
        fds.push_back({c->fd, static_cast<short>(POLLIN | (has_output ? POLLOUT : 0)), 0});
      }
    }
    const int ready = poll(fds.data(), fds.size(), config_.poll_timeout_ms);
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) break;  // only on a programming error (EFAULT/EINVAL); stop() still cleans up
    if (fds[1].revents != 0) {
      std::uint64_t count = 0;
      [[maybe_unused]] const ssize_t n = read(wake_fd_, &count, sizeof count);
    }
    if (fds[0].revents & POLLIN) accept_clients();
    for (std::size_t i = 0; i < polled.size(); ++i) {
      if (fds[i + 2].revents != 0) service(*polled[i], fds[i + 2].revents);
    }
  }
}

void FrameServer::accept_clients() {
  while (true) {
    const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;  // EAGAIN, or a connection that died in the backlog
    std::lock_guard<std::mutex> lock(mutex_);
    if (clients_.size() >= static_cast<std::size_t>(config_.max_clients)) {
      close(fd);
      ++stats_.clients_rejected;
      continue;
    }
    configure_client_socket(fd, config_.send_buffer_bytes);
    auto client = std::make_shared<Client>();
    client->fd = fd;
    client->id = next_client_id_++;
    client->peer_port = local_port(fd, true);
    clients_.push_back(std::move(client));
    ++stats_.clients_accepted;
  }
}

void FrameServer::service(Client& client, short revents) {
  if (revents & (POLLERR | POLLNVAL)) {
    remove_client(client, &FrameServerStats::clients_disconnected);
    return;
  }
  if ((revents & (POLLIN | POLLHUP)) && !read_input(client)) return;
  if (revents & POLLOUT) write_output(client);
}

// Clients have nothing to say: input is counted and discarded; EOF or a reset removes them.
bool FrameServer::read_input(Client& client) {
  std::uint8_t scratch[kReadChunk];
  while (true) {
    const ssize_t n = recv(client.fd, scratch, sizeof scratch, MSG_DONTWAIT);
    if (n > 0) {
      client.input_bytes += static_cast<std::size_t>(n);
      if (client.input_bytes <= config_.max_input_bytes) continue;
      remove_client(client, &FrameServerStats::clients_flooding);
      return false;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    remove_client(client, &FrameServerStats::clients_disconnected);
    return false;
  }
}

bool FrameServer::write_output(Client& client) {
  while (true) {
    if (!client.current) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (client.waiting.empty()) return true;
      client.current = std::move(client.waiting.front());
      client.waiting.pop_front();
      client.offset = 0;
    }
    const std::vector<std::uint8_t>& bytes = *client.current;
    const ssize_t n = send(client.fd, bytes.data() + client.offset, bytes.size() - client.offset,
                           MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    if (n < 0) {  // EPIPE, ECONNRESET: the peer vanished, maybe mid-frame
      remove_client(client, &FrameServerStats::clients_disconnected);
      return false;
    }
    client.offset += static_cast<std::size_t>(n);
    if (client.offset < bytes.size()) continue;
    std::lock_guard<std::mutex> lock(mutex_);
    ++client.frames_sent;
    client.bytes_sent += bytes.size();
    ++stats_.frames_sent;
    stats_.bytes_sent += bytes.size();
    client.current.reset();
  }
}

void FrameServer::remove_client(Client& client, std::uint64_t FrameServerStats::*reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = std::find_if(clients_.begin(), clients_.end(),
                               [&](const std::shared_ptr<Client>& c) { return c.get() == &client; });
  if (it == clients_.end()) return;
  close(client.fd);
  clients_.erase(it);
  ++(stats_.*reason);
}

}  // namespace endoscan::sim
