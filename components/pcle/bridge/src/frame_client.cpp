#include "endoscan/pcle/frame_client.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

namespace endoscan::pcle {
namespace {

std::string errno_text(const std::string& what, int error) { return what + ": " + std::strerror(error); }

// Numeric addresses need no lookup; names go through the resolver (IPv4, as the server).
core::Status resolve(const std::string& host, std::uint16_t port, sockaddr_in* address) {
  *address = sockaddr_in{};
  address->sin_family = AF_INET;
  address->sin_port = htons(port);
  if (inet_pton(AF_INET, host.c_str(), &address->sin_addr) == 1) return core::Status::ok();
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    return core::Status::error("cannot resolve host '" + host + "': " + gai_strerror(rc) +
                               "; set `host` to the frame server's IPv4 address");
  }
  address->sin_addr = reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr;
  freeaddrinfo(found);
  return core::Status::ok();
}

}  // namespace

core::Status validate_frame_client_options(const FrameClientOptions& o) {
  if (o.host.empty()) return core::Status::error("host is empty: give the frame server's address");
  if (o.port == 0) return core::Status::error("port 0: give the frame server's TCP port (1..65535)");
  if (!(o.reconnect_min_s > 0.0) || !(o.reconnect_max_s >= o.reconnect_min_s) || !std::isfinite(o.reconnect_max_s)) {
    return core::Status::error("reconnect delays must satisfy 0 < reconnect_min_s <= reconnect_max_s");
  }
  if (!(o.connect_timeout_s > 0.0) || !(o.idle_timeout_s >= 0.0)) {
    return core::Status::error("connect_timeout_s must be > 0 and idle_timeout_s >= 0 (0 = never)");
  }
  if (o.read_chunk_bytes == 0) return core::Status::error("read_chunk_bytes must be > 0");
  return core::Status::ok();
}

FrameClient::FrameClient(FrameClientOptions options, Callbacks callbacks)
    : options_(std::move(options)), callbacks_(std::move(callbacks)) {
  if (core::Status valid = validate_frame_client_options(options_); !valid) {
    throw std::invalid_argument("FrameClientOptions: " + valid.message());
  }
  FrameDecoder check(options_.decoder);  // throws on bad decoder limits, before the thread runs
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::runtime_error(errno_text("FrameClient: eventfd", errno));
  chunk_.resize(options_.read_chunk_bytes);
  worker_ = std::thread([this] { run(); });
}

FrameClient::~FrameClient() {
  stop();
  close(wake_fd_);
}

void FrameClient::stop() {
  stopping_ = true;
  const std::uint64_t one = 1;
  if (write(wake_fd_, &one, sizeof one) < 0) {
    // The counter only fails to grow when it is already huge: the thread is woken anyway.
  }
  if (worker_.joinable()) worker_.join();
}

FrameClientStats FrameClient::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

int FrameClient::to_poll_ms(double seconds) const {
  return static_cast<int>(std::ceil(std::min(seconds, 3600.0) * 1e3));
}

bool FrameClient::wait_for_stop(double timeout_s) const {
  pollfd wake{wake_fd_, POLLIN, 0};
  poll(&wake, 1, to_poll_ms(timeout_s));
  return stopping_;
}

void FrameClient::run() {
  double backoff_s = options_.reconnect_min_s;
  while (!stopping_) {
    int fd = -1;
    ConnectionEvent event;
    if (core::Status connected = connect_once(&fd); connected) {
      backoff_s = options_.reconnect_min_s;
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.connections;
        stats_.connected = true;
      }
      report({ConnectionEvent::Kind::connected, "", 0.0});
      event = {ConnectionEvent::Kind::lost, stream(fd), backoff_s};
      close(fd);
    } else {
      event = {ConnectionEvent::Kind::connect_failed, connected.message(), backoff_s};
    }
    if (stopping_) break;
    report(event);
    if (wait_for_stop(backoff_s)) break;
    backoff_s = std::min(2.0 * backoff_s, options_.reconnect_max_s);
  }
}

core::Status FrameClient::connect_once(int* fd) {
  sockaddr_in address{};
  if (core::Status resolved = resolve(options_.host, options_.port, &address); !resolved) return resolved;
  const int s = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (s < 0) return core::Status::error(errno_text("socket", errno));
  const int rc = connect(s, reinterpret_cast<const sockaddr*>(&address), sizeof address);
  core::Status status = rc == 0 ? core::Status::ok()
                        : errno == EINPROGRESS ? wait_connected(s)
                                               : core::Status::error(errno_text("connect", errno));
  if (!status) {
    close(s);
    return status;
  }
  *fd = s;
  return status;
}

core::Status FrameClient::wait_connected(int fd) {
  pollfd fds[2] = {{fd, POLLOUT, 0}, {wake_fd_, POLLIN, 0}};
  const int n = poll(fds, 2, to_poll_ms(options_.connect_timeout_s));
  if (n < 0) return core::Status::error(errno_text("poll", errno));
  if (n == 0) return core::Status::error("connect timed out after " + std::to_string(options_.connect_timeout_s) + " s");
  if (stopping_) return core::Status::error("stopping");
  int error = 0;
  socklen_t length = sizeof error;
  if (getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length) != 0) error = errno;
  return error == 0 ? core::Status::ok() : core::Status::error(errno_text("connect", error));
}

// Reads until the peer goes away, the line stays silent too long, or stop(); returns why.
std::string FrameClient::stream(int fd) {
  FrameDecoder decoder(options_.decoder);
  last_sequence_.reset();
  std::string why;
  const int timeout_ms = options_.idle_timeout_s > 0.0 ? to_poll_ms(options_.idle_timeout_s) : -1;
  while (!stopping_ && why.empty()) {
    pollfd fds[2] = {{fd, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    const int n = poll(fds, 2, timeout_ms);
    if (n < 0 && errno != EINTR) why = errno_text("poll", errno);
    if (n == 0) why = "no data for " + std::to_string(options_.idle_timeout_s) + " s (idle_timeout_s)";
    if (n <= 0 || stopping_) continue;
    bool closed = false;
    if (core::Status read = read_available(fd, decoder, &closed); !read) why = read.message();
    if (closed && why.empty()) why = "the server closed the connection";
  }
  decoder.end_of_stream();  // a frame cut short by the close is reported as truncated
  deliver(decoder);
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.disconnects;
  stats_.connected = false;
  return why;
}

core::Status FrameClient::read_available(int fd, FrameDecoder& decoder, bool* closed) {
  const ssize_t got = recv(fd, chunk_.data(), chunk_.size(), 0);
  if (got < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return core::Status::ok();
    return core::Status::error(errno_text("recv", errno));
  }
  *closed = got == 0;
  if (got == 0) return core::Status::ok();
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.bytes_received += static_cast<std::uint64_t>(got);
  }
  decoder.feed(chunk_.data(), static_cast<std::size_t>(got));
  deliver(decoder);
  return core::Status::ok();
}

void FrameClient::deliver(FrameDecoder& decoder) {
  while (std::optional<FrameDecoder::Item> item = decoder.pop()) {
    if (item->frame) {
      count_frame(item->frame->header);
      if (callbacks_.on_frame) callbacks_.on_frame(*item->frame);
    } else if (item->error) {
      count_error(*item->error);
      if (callbacks_.on_error) callbacks_.on_error(*item->error);
    }
  }
}

// A jump forward is frames the server dropped for us; a jump back is a restarted server.
void FrameClient::count_frame(const FrameHeader& header) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.frames;
  if (last_sequence_ && header.sequence > *last_sequence_ + 1) {
    ++stats_.sequence_gaps;
    stats_.frames_missed += header.sequence - *last_sequence_ - 1;
  }
  last_sequence_ = header.sequence;
}

void FrameClient::count_error(const DecodeError& error) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.decode_errors;
  ++stats_.errors_by_kind.at(static_cast<std::size_t>(error.kind));
  stats_.bytes_skipped += error.skipped_bytes;
}

void FrameClient::report(const ConnectionEvent& event) {
  if (event.kind == ConnectionEvent::Kind::connect_failed) {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.connect_failures;
  }
  if (callbacks_.on_connection) callbacks_.on_connection(event);
}

}  // namespace endoscan::pcle
