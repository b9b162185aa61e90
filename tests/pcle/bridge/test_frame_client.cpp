// FrameClient against a tiny frame server in the test, on an ephemeral loopback port.
#include "endoscan/pcle/frame_client.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

namespace {

using endoscan::pcle::ConnectionEvent;
using endoscan::pcle::DecodeError;
using endoscan::pcle::Frame;
using endoscan::pcle::FrameClient;
using endoscan::pcle::FrameClientOptions;
using Bytes = std::vector<std::uint8_t>;
using Kind = DecodeError::Kind;

constexpr double kWaitS = 10.0;

template <class Condition>
bool wait_until(Condition condition, double timeout_s = kWaitS) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return condition();
}

// A listening loopback socket that serves one client at a time, driven by the test thread.
class TestServer {
 public:
  TestServer() {
    listen_fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    EXPECT_EQ(listen(listen_fd_, 4), 0);
    socklen_t length = sizeof address;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
  }
  ~TestServer() {
    drop_client();
    close(listen_fd_);
  }
  TestServer(const TestServer&) = delete;
  TestServer& operator=(const TestServer&) = delete;

  std::uint16_t port() const { return port_; }
  bool accept_client(double timeout_s = kWaitS) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout_s * 1e3)) != 1) return false;
    drop_client();
    client_fd_ = accept(listen_fd_, nullptr, nullptr);
    return client_fd_ >= 0;
  }
  // Sends in pieces of `chunk` bytes so frames straddle reads.
  bool send_bytes(const Bytes& bytes, std::size_t chunk = 7919) {
    for (std::size_t at = 0; at < bytes.size();) {
      const std::size_t n = std::min(chunk, bytes.size() - at);
      const ssize_t sent = send(client_fd_, bytes.data() + at, n, MSG_NOSIGNAL);
      if (sent <= 0) return false;
      at += static_cast<std::size_t>(sent);
    }
    return true;
  }
  void drop_client() {
    if (client_fd_ >= 0) close(client_fd_);
    client_fd_ = -1;
  }

 private:
  int listen_fd_ = -1;
  int client_fd_ = -1;
  std::uint16_t port_ = 0;
};

// Pixels that depend on the sequence and never contain "PCLE" (all below 'C').
cv::Mat test_image(std::uint64_t sequence, int width = 64, int height = 48) {
  cv::Mat image(height, width, CV_8UC1);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) image.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>((r * 7 + c + sequence) % 60);
  }
  return image;
}

Bytes frame_bytes(std::uint64_t sequence) {
  return endoscan::pcle::encode_frame(test_image(sequence), sequence, 1000 + static_cast<std::int64_t>(sequence));
}

void append(Bytes& out, const Bytes& more) { out.insert(out.end(), more.begin(), more.end()); }

// What the callbacks saw, readable from the test thread.
class Collector {
 public:
  FrameClient::Callbacks callbacks() {
    FrameClient::Callbacks c;
    c.on_frame = [this](const Frame& f) { locked([&] { frames_.push_back(f); }); };
    c.on_error = [this](const DecodeError& e) { locked([&] { errors_.push_back(e.kind); }); };
    c.on_connection = [this](const ConnectionEvent& e) { locked([&] { events_.push_back(e); }); };
    return c;
  }
  std::vector<Frame> frames() const { return copy(frames_); }
  std::vector<Kind> errors() const { return copy(errors_); }
  std::vector<ConnectionEvent> events() const { return copy(events_); }
  std::size_t frame_count() const { return copy(frames_).size(); }
  std::size_t count(ConnectionEvent::Kind kind) const {
    std::size_t n = 0;
    for (const ConnectionEvent& e : events()) n += e.kind == kind ? 1 : 0;
    return n;
  }

 private:
  template <class F>
  void locked(F f) {
    std::lock_guard<std::mutex> lock(mutex_);
    f();
  }
  template <class T>
  T copy(const T& value) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return value;
  }
  mutable std::mutex mutex_;
  std::vector<Frame> frames_;
  std::vector<Kind> errors_;
  std::vector<ConnectionEvent> events_;
};

FrameClientOptions fast_options(std::uint16_t port) {
  FrameClientOptions o;
  o.port = port;
  o.reconnect_min_s = 0.01;
  o.reconnect_max_s = 0.04;
  return o;
}

std::vector<std::uint64_t> sequences(const std::vector<Frame>& frames) {
  std::vector<std::uint64_t> out;
  out.reserve(frames.size());
  for (const Frame& f : frames) out.push_back(f.header.sequence);
  return out;
}

TEST(FrameClient, FramesArriveIntactAndInOrder) {
  TestServer server;
  Collector seen;
  FrameClient client(fast_options(server.port()), seen.callbacks());
  ASSERT_TRUE(server.accept_client());
  Bytes stream;
  for (std::uint64_t s = 10; s < 30; ++s) append(stream, frame_bytes(s));
  cv::Mat deep(5, 3, CV_16UC1);
  for (int i = 0; i < 15; ++i) deep.at<std::uint16_t>(i / 3, i % 3) = static_cast<std::uint16_t>(1000 * i + 7);
  append(stream, endoscan::pcle::encode_frame(deep, 30, 1030));
  ASSERT_TRUE(server.send_bytes(stream));
  ASSERT_TRUE(wait_until([&] { return seen.frame_count() == 21; })) << seen.frame_count();
  const std::vector<Frame> frames = seen.frames();
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(frames[i].header.sequence, 10 + i);
    EXPECT_EQ(frames[i].header.timestamp_ns, 1010 + static_cast<std::int64_t>(i));
    EXPECT_EQ(cv::norm(frames[i].image(), test_image(10 + i), cv::NORM_INF), 0.0) << "frame " << i;
  }
  EXPECT_EQ(cv::norm(frames[20].image(), deep, cv::NORM_INF), 0.0);
  const auto stats = client.stats();
  EXPECT_EQ(stats.frames, 21U);
  EXPECT_EQ(stats.decode_errors, 0U);
  EXPECT_EQ(stats.sequence_gaps, 0U);
  EXPECT_EQ(stats.bytes_received, stream.size());
  EXPECT_TRUE(stats.connected);
  EXPECT_EQ(seen.count(ConnectionEvent::Kind::connected), 1U);
}

TEST(FrameClient, SequenceGapsAreCountedNotErrors) {
  TestServer server;
  Collector seen;
  FrameClient client(fast_options(server.port()), seen.callbacks());
  ASSERT_TRUE(server.accept_client());
  Bytes stream;
  for (std::uint64_t s : {0, 1, 5, 6, 9}) append(stream, frame_bytes(s));
  ASSERT_TRUE(server.send_bytes(stream));
  ASSERT_TRUE(wait_until([&] { return seen.frame_count() == 5; }));
  const auto stats = client.stats();
  EXPECT_EQ(stats.sequence_gaps, 2U);
  EXPECT_EQ(stats.frames_missed, 5U);
  EXPECT_EQ(stats.decode_errors, 0U);
}

// Garbage, a bad magic, a size mismatch and a cut-short frame, each between good frames.
TEST(FrameClient, MalformedFramesAreCountedAndGoodOnesStillArrive) {
  TestServer server;
  Collector seen;
  FrameClient client(fast_options(server.port()), seen.callbacks());
  ASSERT_TRUE(server.accept_client());
  Bytes stream = frame_bytes(0);
  append(stream, Bytes(500, 0x11));
  append(stream, frame_bytes(1));
  Bytes bad_magic = frame_bytes(100);
  bad_magic[0] = 'X';
  append(stream, bad_magic);
  append(stream, frame_bytes(2));
  Bytes mismatch = frame_bytes(101);
  mismatch[32] = static_cast<std::uint8_t>(mismatch[32] + 1);  // payload_bytes one too many
  append(stream, mismatch);
  append(stream, frame_bytes(3));
  // A big frame abandoned early: what follows cannot complete it, so the decoder must find
  // the next header inside the would-be payload (however the bytes are chunked).
  const Bytes cut = endoscan::pcle::encode_frame(test_image(102, 300, 300), 102, 0);
  stream.insert(stream.end(), cut.begin(), cut.begin() + 200);
  append(stream, frame_bytes(4));
  ASSERT_TRUE(server.send_bytes(stream, 1000));
  ASSERT_TRUE(wait_until([&] { return seen.frame_count() == 5; })) << seen.frame_count();
  EXPECT_EQ(sequences(seen.frames()), (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(seen.errors(), (std::vector<Kind>{Kind::bad_magic, Kind::bad_magic, Kind::size_mismatch, Kind::truncated}));
  const auto stats = client.stats();
  EXPECT_EQ(stats.decode_errors, 4U);
  EXPECT_EQ(stats.errors_by_kind.at(static_cast<std::size_t>(Kind::bad_magic)), 2U);
  EXPECT_EQ(stats.errors_by_kind.at(static_cast<std::size_t>(Kind::size_mismatch)), 1U);
  EXPECT_EQ(stats.errors_by_kind.at(static_cast<std::size_t>(Kind::truncated)), 1U);
  EXPECT_GE(stats.bytes_skipped, 500U + bad_magic.size() + 200U);
  EXPECT_TRUE(stats.connected) << "malformed data must not cost the connection";
}

TEST(FrameClient, ServerClosingMidFrameIsTruncationThenReconnectAndFramesResume) {
  TestServer server;
  Collector seen;
  FrameClient client(fast_options(server.port()), seen.callbacks());
  ASSERT_TRUE(server.accept_client());
  Bytes stream;
  for (std::uint64_t s = 0; s < 3; ++s) append(stream, frame_bytes(s));
  const Bytes cut = frame_bytes(3);
  stream.insert(stream.end(), cut.begin(), cut.begin() + 100);
  ASSERT_TRUE(server.send_bytes(stream));
  ASSERT_TRUE(wait_until([&] { return seen.frame_count() == 3; }));
  server.drop_client();
  ASSERT_TRUE(server.accept_client()) << "the client did not come back";
  stream.clear();
  for (std::uint64_t s = 50; s < 53; ++s) append(stream, frame_bytes(s));
  ASSERT_TRUE(server.send_bytes(stream));
  ASSERT_TRUE(wait_until([&] { return seen.frame_count() == 6; }));
  EXPECT_EQ(sequences(seen.frames()), (std::vector<std::uint64_t>{0, 1, 2, 50, 51, 52}));
  EXPECT_EQ(seen.errors(), std::vector<Kind>{Kind::truncated});
  const std::vector<ConnectionEvent> events = seen.events();
  ASSERT_GE(events.size(), 3U);
  EXPECT_EQ(events[0].kind, ConnectionEvent::Kind::connected);
  EXPECT_EQ(events[1].kind, ConnectionEvent::Kind::lost);
  EXPECT_NE(events[1].detail.find("closed"), std::string::npos) << events[1].detail;
  EXPECT_DOUBLE_EQ(events[1].retry_in_s, 0.01) << "a connection that worked restarts the backoff";
  EXPECT_EQ(events.back().kind, ConnectionEvent::Kind::connected);
  const auto stats = client.stats();
  EXPECT_EQ(stats.connections, 2U);
  EXPECT_EQ(stats.disconnects, 1U);
  EXPECT_EQ(stats.sequence_gaps, 0U) << "the jump across a reconnect is not a gap";
}

// A port that was free a moment ago and has no listener.
std::uint16_t unused_port() {
  TestServer probe;
  return probe.port();
}

TEST(FrameClient, NoServerRetriesWithDoublingBackoffUntilOneAppears) {
  const std::uint16_t port = unused_port();
  Collector seen;
  FrameClient client(fast_options(port), seen.callbacks());
  ASSERT_TRUE(wait_until([&] { return seen.count(ConnectionEvent::Kind::connect_failed) >= 5; }));
  const std::vector<ConnectionEvent> events = seen.events();
  const std::vector<double> expected = {0.01, 0.02, 0.04, 0.04, 0.04};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(events[i].kind, ConnectionEvent::Kind::connect_failed);
    EXPECT_DOUBLE_EQ(events[i].retry_in_s, expected[i]) << "attempt " << i;
  }
  EXPECT_NE(events[0].detail.find("refused"), std::string::npos) << events[0].detail;
  EXPECT_FALSE(client.stats().connected);
  EXPECT_EQ(client.stats().frames, 0U);
}

TEST(FrameClient, StopsPromptlyInTheMiddleOfALongBackoff) {
  FrameClientOptions options = fast_options(unused_port());
  options.reconnect_min_s = options.reconnect_max_s = 60.0;
  Collector seen;
  auto client = std::make_unique<FrameClient>(options, seen.callbacks());
  ASSERT_TRUE(wait_until([&] { return seen.count(ConnectionEvent::Kind::connect_failed) == 1; }));
  const auto start = std::chrono::steady_clock::now();
  client.reset();
  // Liveness, not speed: anything near the 60 s backoff would mean the wake-up is broken.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
}

TEST(FrameClient, StopsWhileConnectedAndStreaming) {
  TestServer server;
  Collector seen;
  auto client = std::make_unique<FrameClient>(fast_options(server.port()), seen.callbacks());
  ASSERT_TRUE(server.accept_client());
  ASSERT_TRUE(server.send_bytes(frame_bytes(0)));
  ASSERT_TRUE(wait_until([&] { return seen.frame_count() == 1; }));
  client.reset();
  EXPECT_EQ(seen.count(ConnectionEvent::Kind::lost), 0U) << "stopping is not a lost server";
}

TEST(FrameClient, SilentServerCountsAsLostAfterTheIdleTimeout) {
  TestServer server;
  Collector seen;
  FrameClientOptions options = fast_options(server.port());
  options.idle_timeout_s = 0.05;
  FrameClient client(options, seen.callbacks());
  ASSERT_TRUE(server.accept_client());
  ASSERT_TRUE(wait_until([&] { return seen.count(ConnectionEvent::Kind::lost) >= 1; }));
  const std::vector<ConnectionEvent> events = seen.events();
  EXPECT_NE(events.at(1).detail.find("no data"), std::string::npos) << events.at(1).detail;
  EXPECT_TRUE(server.accept_client()) << "it reconnects after an idle timeout";
}

TEST(FrameClient, HostNamesAreResolved) {
  TestServer server;
  Collector seen;
  FrameClientOptions options = fast_options(server.port());
  options.host = "localhost";
  FrameClient client(options, seen.callbacks());
  ASSERT_TRUE(server.accept_client());
  ASSERT_TRUE(server.send_bytes(frame_bytes(7)));
  EXPECT_TRUE(wait_until([&] { return seen.frame_count() == 1; }));
}

TEST(FrameClient, BadOptionsAreRejectedWithTheReason) {
  FrameClientOptions o;
  o.port = 0;
  EXPECT_FALSE(endoscan::pcle::validate_frame_client_options(o));
  o = FrameClientOptions{};
  o.reconnect_min_s = 3.0;
  o.reconnect_max_s = 1.0;
  const auto status = endoscan::pcle::validate_frame_client_options(o);
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("reconnect_min_s"), std::string::npos);
  EXPECT_THROW(FrameClient(o, {}), std::invalid_argument);
  o = FrameClientOptions{};
  o.host.clear();
  EXPECT_FALSE(endoscan::pcle::validate_frame_client_options(o));
  EXPECT_TRUE(endoscan::pcle::validate_frame_client_options(FrameClientOptions{}));
}

}  // namespace
