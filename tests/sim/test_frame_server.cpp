// Tests of the pCLE frame framing (encoder, incremental decoder) and the TCP frame server.
#include "endoscan/sim/frame_protocol.hpp"
#include "endoscan/sim/frame_server.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <functional>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

namespace endoscan::sim {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

cv::Mat test_image(std::uint64_t sequence, int width = 300, int height = 300) {
  cv::Mat image(height, width, CV_8UC1);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) image.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(r * 7 + c + sequence);
  }
  return image;
}

Bytes frame_bytes(std::uint64_t sequence, int width = 300, int height = 300) {
  return encode_frame(test_image(sequence, width, height), sequence, 1000 + static_cast<std::int64_t>(sequence));
}

struct Decoded {
  std::vector<Frame> frames;
  std::vector<DecodeError> errors;
};

Decoded drain(FrameDecoder& decoder) {
  Decoded out;
  while (auto item = decoder.pop()) {
    if (item->frame) out.frames.push_back(std::move(*item->frame));
    if (item->error) out.errors.push_back(std::move(*item->error));
  }
  return out;
}

Decoded decode_all(const Bytes& stream, std::size_t chunk = 1 << 20, bool end = true) {
  FrameDecoder decoder;
  for (std::size_t i = 0; i < stream.size(); i += chunk) {
    decoder.feed(stream.data() + i, std::min(chunk, stream.size() - i));
  }
  if (end) decoder.end_of_stream();
  return drain(decoder);
}

void append(Bytes& to, const Bytes& from) { to.insert(to.end(), from.begin(), from.end()); }

// ---------------------------------------------------------------------------------------
// Framing

TEST(FrameProtocol, HeaderLayoutIsLittleEndianAsDocumented) {
  FrameHeader h;
  h.pixel_format = PixelFormat::mono16;
  h.sequence = 0x0102030405060708ULL;
  h.timestamp_ns = -2;
  h.width = 3;
  h.height = 2;
  h.payload_bytes = 12;
  std::uint8_t bytes[kFrameHeaderBytes];
  encode_header(h, bytes);
  const std::uint8_t expected[kFrameHeaderBytes] = {
      'P', 'C', 'L', 'E', 1, 0, 2, 0,                       // magic, version, pixel_format
      8, 7, 6, 5, 4, 3, 2, 1,                               // sequence
      0xfe, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,       // timestamp_ns = -2
      3, 0, 0, 0, 2, 0, 0, 0, 12, 0, 0, 0};                 // width, height, payload_bytes
  EXPECT_EQ(0, std::memcmp(bytes, expected, kFrameHeaderBytes));
  h.payload_bytes = 11;
  EXPECT_THROW(encode_header(h, bytes), std::invalid_argument);
}

TEST(FrameProtocol, Mono16PixelsAreLittleEndian) {
  cv::Mat image(1, 2, CV_16UC1);
  image.at<std::uint16_t>(0, 0) = 0x1234;
  image.at<std::uint16_t>(0, 1) = 0xabcd;
  const Bytes bytes = encode_frame(image, 5, 6);
  ASSERT_EQ(bytes.size(), kFrameHeaderBytes + 4);
  EXPECT_EQ(bytes[36], 0x34);
  EXPECT_EQ(bytes[37], 0x12);
  EXPECT_EQ(bytes[38], 0xcd);
  EXPECT_EQ(bytes[39], 0xab);
  const Decoded d = decode_all(bytes);
  ASSERT_EQ(d.frames.size(), 1u);
  EXPECT_EQ(d.frames[0].image().at<std::uint16_t>(0, 1), 0xabcd);
  EXPECT_THROW(encode_frame(cv::Mat(), 0, 0), std::invalid_argument);
  EXPECT_THROW(encode_frame(cv::Mat(2, 2, CV_32F), 0, 0), std::invalid_argument);
}

TEST(FrameDecoder, ValidStreamInAnyChunking) {
  Bytes stream;
  for (std::uint64_t s = 0; s < 3; ++s) append(stream, frame_bytes(s, 40 + static_cast<int>(s), 30));
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{36}, std::size_t{1000}, stream.size()}) {
    const Decoded d = decode_all(stream, chunk);
    ASSERT_EQ(d.frames.size(), 3u) << "chunk " << chunk;
    EXPECT_TRUE(d.errors.empty());
    for (std::uint64_t s = 0; s < 3; ++s) {
      const Frame& f = d.frames[s];
      EXPECT_EQ(f.header.sequence, s);
      EXPECT_EQ(f.header.timestamp_ns, 1000 + static_cast<std::int64_t>(s));
      EXPECT_EQ(f.header.width, 40u + s);
      EXPECT_EQ(cv::norm(f.image(), test_image(s, 40 + static_cast<int>(s), 30), cv::NORM_INF), 0.0);
    }
  }
}

TEST(FrameDecoder, TruncatedAtTheEndIsReported) {
  Bytes stream = frame_bytes(0);
  const Bytes second = frame_bytes(1);
  stream.insert(stream.end(), second.begin(), second.begin() + 5000);
  FrameDecoder decoder;
  decoder.feed(stream.data(), stream.size());
  Decoded d = drain(decoder);
  EXPECT_EQ(d.frames.size(), 1u);
  EXPECT_TRUE(d.errors.empty());  // it could still arrive
  decoder.end_of_stream();
  d = drain(decoder);
  ASSERT_EQ(d.errors.size(), 1u);
  EXPECT_EQ(d.errors[0].kind, DecodeError::Kind::truncated);
  EXPECT_EQ(d.errors[0].skipped_bytes, 5000u);
  EXPECT_EQ(decoder.pending_bytes(), 0u);
}

TEST(FrameDecoder, FrameCutShortMidStreamLosesOnlyThatFrame) {
  Bytes stream = frame_bytes(0);
  const Bytes cut = frame_bytes(1);
  stream.insert(stream.end(), cut.begin(), cut.begin() + 40000);
  append(stream, frame_bytes(2));
  append(stream, frame_bytes(3));
  const Decoded d = decode_all(stream, 4096);
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_EQ(d.frames[0].header.sequence, 0u);
  EXPECT_EQ(d.frames[1].header.sequence, 2u);
  EXPECT_EQ(d.frames[2].header.sequence, 3u);
  ASSERT_EQ(d.errors.size(), 1u);
  EXPECT_EQ(d.errors[0].kind, DecodeError::Kind::truncated);
  EXPECT_EQ(d.errors[0].stream_offset, cut.size());
}

TEST(FrameDecoder, BadMagicResynchronisesAtTheNextFrame) {
  Bytes stream(100);
  std::mt19937 rng(3);
  for (auto& b : stream) b = static_cast<std::uint8_t>('a' + rng() % 26);  // lower case: no "PCLE"
  append(stream, frame_bytes(7));
  stream.push_back('P');  // a lone stray byte after it, then more frames
  append(stream, frame_bytes(8));
  for (std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{5000}}) {
    const Decoded d = decode_all(stream, chunk);
    ASSERT_EQ(d.frames.size(), 2u) << chunk;
    EXPECT_EQ(d.frames[0].header.sequence, 7u);
    EXPECT_EQ(d.frames[1].header.sequence, 8u);
    ASSERT_EQ(d.errors.size(), 2u) << chunk;  // one per bad run, not one per byte
    EXPECT_EQ(d.errors[0].kind, DecodeError::Kind::bad_magic);
    EXPECT_EQ(d.errors[0].stream_offset, 0u);
    EXPECT_EQ(d.errors[0].skipped_bytes, 100u);
    EXPECT_EQ(d.errors[1].skipped_bytes, 1u);
  }
}

TEST(FrameDecoder, SizeMismatchAndBadFieldsAreRejected) {
  struct Case {
    std::function<void(Bytes&)> corrupt;
    DecodeError::Kind kind;
  };
  const std::vector<Case> cases = {
      {[](Bytes& b) { b[32] ^= 1; }, DecodeError::Kind::size_mismatch},            // payload_bytes
      {[](Bytes& b) { b[24] = 0; b[25] = 0; }, DecodeError::Kind::size_mismatch},  // width = 0
      {[](Bytes& b) { b[4] = 2; }, DecodeError::Kind::bad_version},
      {[](Bytes& b) { b[6] = 9; }, DecodeError::Kind::bad_format},
      {[](Bytes& b) { b[27] = 0x7f; }, DecodeError::Kind::too_large},               // width ~2^30
  };
  for (const Case& c : cases) {
    Bytes bad = frame_bytes(1);
    c.corrupt(bad);
    Bytes stream = frame_bytes(0);
    append(stream, bad);
    append(stream, frame_bytes(2));
    const Decoded d = decode_all(stream, 1500);
    ASSERT_EQ(d.frames.size(), 2u);
    EXPECT_EQ(d.frames[0].header.sequence, 0u);
    EXPECT_EQ(d.frames[1].header.sequence, 2u);
    ASSERT_EQ(d.errors.size(), 1u);
    EXPECT_EQ(d.errors[0].kind, c.kind) << d.errors[0].message;
    EXPECT_EQ(d.errors[0].skipped_bytes, bad.size());
  }
}

TEST(FrameDecoder, MagicInsideGarbageDoesNotDerailIt) {
  Bytes stream = {'P', 'C', 'L', 'E', 9, 9, 9, 9};  // a magic with a nonsense header
  stream.resize(200, 0xee);
  append(stream, frame_bytes(4));
  const Decoded d = decode_all(stream, 64);
  ASSERT_EQ(d.frames.size(), 1u);
  EXPECT_EQ(d.frames[0].header.sequence, 4u);
  EXPECT_GE(d.errors.size(), 1u);
  FrameDecoder decoder;
  decoder.feed(stream.data(), stream.size());
  EXPECT_EQ(decoder.stats().bytes_skipped, 200u);
  EXPECT_EQ(decoder.stats().frames, 1u);
}

// ---------------------------------------------------------------------------------------
// Server

int connect_to(std::uint16_t port, int receive_buffer_bytes = 0) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (receive_buffer_bytes > 0) {
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
  }
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(fd);
    return -1;
  }
  timeval timeout{0, 200000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  return fd;
}

std::uint16_t local_port_of(int fd) {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  return ntohs(address.sin_port);
}

bool wait_until(const std::function<bool()>& done, double timeout_s = 3.0) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// Reads a socket on its own thread and decodes it, recording when each frame arrived.
class Reader {
 public:
  explicit Reader(int fd) : fd_(fd), thread_([this] { run(); }) {}
  ~Reader() {
    stop_ = true;
    thread_.join();
    close(fd_);
  }
  std::vector<std::pair<std::uint64_t, Clock::time_point>> frames() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }
  std::size_t count() const { return frames().size(); }
  std::uint64_t errors() const { return errors_; }
  bool closed() const { return closed_; }

 private:
  void run() {
    std::vector<std::uint8_t> buffer(65536);
    while (!stop_) {
      const ssize_t n = recv(fd_, buffer.data(), buffer.size(), 0);
      if (n == 0) closed_ = true;
      if (n <= 0) {
        if (closed_) return;
        continue;  // timeout: look at stop_
      }
      decoder_.feed(buffer.data(), static_cast<std::size_t>(n));
      const auto now = Clock::now();
      while (auto item = decoder_.pop()) {
        if (item->error) ++errors_;
        if (!item->frame) continue;
        std::lock_guard<std::mutex> lock(mutex_);
        frames_.emplace_back(item->frame->header.sequence, now);
      }
    }
  }
  int fd_;
  FrameDecoder decoder_;
  mutable std::mutex mutex_;
  std::vector<std::pair<std::uint64_t, Clock::time_point>> frames_;
  std::atomic<std::uint64_t> errors_{0};
  std::atomic<bool> stop_{false}, closed_{false};
  std::thread thread_;
};

/// Publishes frames first..count-1 at `rate_hz` (a burst faster than the clients drain
/// would overflow the bounded queues by design), returning the publish times.
std::vector<Clock::time_point> publish_at_rate(FrameServer& server, int count, double rate_hz = 80.0,
                                               int first = 0) {
  std::vector<Clock::time_point> times;
  const auto start = Clock::now();
  for (int i = first; i < count; ++i) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>((i - first) / rate_hz)));
    times.push_back(Clock::now());
    server.publish(test_image(static_cast<std::uint64_t>(i)), static_cast<std::uint64_t>(i), i);
  }
  return times;
}

void expect_all_in_order(const Reader& reader, int count) {
  const auto frames = reader.frames();
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) EXPECT_EQ(frames[i].first, static_cast<std::uint64_t>(i));
  EXPECT_EQ(reader.errors(), 0u);
}

TEST(FrameServer, ServesEveryFrameToAClient) {
  FrameServer server;
  ASSERT_NE(server.port(), 0);
  Reader reader(connect_to(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 1; }));
  publish_at_rate(server, 10);
  ASSERT_TRUE(wait_until([&] { return reader.count() == 10; }));
  expect_all_in_order(reader, 10);
  EXPECT_EQ(server.stats().frames_sent, 10u);
}

TEST(FrameServer, SlowClientDropsFramesWithoutStallingTheOthers) {
  FrameServerConfig config;
  // Kernel buffers of a few frames, so the slow client's stall shows within ~10 frames (far
  // smaller ones stall everyone on delayed ACKs, see FRAME_SERVER.md).
  config.send_buffer_bytes = 262144;
  config.send_queue_frames = 4;
  FrameServer server(config);
  const int slow = connect_to(server.port(), 4096);
  ASSERT_GE(slow, 0);
  Reader fast(connect_to(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 2; }));
  const int count = 120;  // 1.5 s at 80 Hz
  const auto published = publish_at_rate(server, count, 80.0);
  ASSERT_TRUE(wait_until([&] { return fast.count() == static_cast<std::size_t>(count); }));
  expect_all_in_order(fast, count);
  // At rate: every frame within 100 ms of publication (8 frame periods; a loaded 2-core CI
  // box can deschedule a thread for tens of ms), most within a frame period.
  const auto frames = fast.frames();
  std::vector<double> latency_ms;
  latency_ms.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    latency_ms.push_back(std::chrono::duration<double, std::milli>(frames[i].second - published[i]).count());
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  EXPECT_LT(latency_ms.back(), 100.0);
  EXPECT_LT(latency_ms[count / 2], 12.5);
  // The slow client lost frames, counted against it alone.
  const std::uint16_t slow_port = local_port_of(slow);
  std::uint64_t slow_dropped = 0, fast_dropped = 0;
  for (const auto& c : server.clients()) (c.peer_port == slow_port ? slow_dropped : fast_dropped) += c.frames_dropped;
  EXPECT_GT(slow_dropped, 50u);
  EXPECT_EQ(fast_dropped, 0u);
  // What it does get is a well-formed stream: whole frames, in order, with gaps.
  FrameDecoder decoder;
  std::vector<std::uint8_t> buffer(65536);
  for (ssize_t n; (n = recv(slow, buffer.data(), buffer.size(), 0)) > 0;) decoder.feed(buffer.data(), n);
  const Decoded d = drain(decoder);
  EXPECT_TRUE(d.errors.empty());
  EXPECT_EQ(decoder.pending_bytes(), 0u);
  ASSERT_GE(d.frames.size(), 2u);
  for (std::size_t i = 1; i < d.frames.size(); ++i) EXPECT_GT(d.frames[i].header.sequence, d.frames[i - 1].header.sequence);
  EXPECT_EQ(d.frames.back().header.sequence, static_cast<std::uint64_t>(count - 1));
  close(slow);
}

// A child process connects, reads part of a frame, reports through a pipe and waits to be
// killed: the kernel then resets its connection mid-frame, as when a viewer crashes.
pid_t spawn_partial_reader(std::uint16_t port, int ready_fd) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int fd = socket(AF_INET, SOCK_STREAM, 0);  // async-signal-safe calls only after fork
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) _exit(1);
  char buffer[1000];
  std::size_t got = 0;
  while (got < sizeof buffer) {
    const ssize_t n = recv(fd, buffer + got, sizeof buffer - got, 0);
    if (n <= 0) _exit(2);
    got += static_cast<std::size_t>(n);
  }
  const char ok = 'k';
  if (write(ready_fd, &ok, 1) != 1) _exit(3);
  while (true) pause();
}

TEST(FrameServer, ClientKilledMidFrameDoesNotDisturbTheOthers) {
  FrameServer server;
  Reader fast(connect_to(server.port()));
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = spawn_partial_reader(server.port(), ready[1]);
  ASSERT_GT(child, 0);
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 2; }));
  const int count = 80;
  std::thread publisher([&] { publish_at_rate(server, count, 80.0); });
  pollfd p{ready[0], POLLIN, 0};
  const bool child_read = poll(&p, 1, 10000) == 1;  // generous: the child is spawned and scheduled on a loaded machine
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  publisher.join();
  close(ready[0]);
  close(ready[1]);
  ASSERT_TRUE(child_read) << "the child never got its first 1000 bytes";
  ASSERT_TRUE(wait_until([&] { return fast.count() == static_cast<std::size_t>(count); }));
  expect_all_in_order(fast, count);
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 1; }));
  EXPECT_EQ(server.stats().clients_disconnected, 1u);
}

TEST(FrameServer, ConnectionResetIsRemovedQuietly) {
  FrameServer server;
  Reader fast(connect_to(server.port()));
  const int victim = connect_to(server.port());
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 2; }));
  server.publish(test_image(0), 0, 0);
  char buffer[500];
  ASSERT_EQ(recv(victim, buffer, sizeof buffer, MSG_WAITALL), 500);
  const linger reset{1, 0};  // close() now sends RST: a vanished peer, mid-frame
  setsockopt(victim, SOL_SOCKET, SO_LINGER, &reset, sizeof reset);
  close(victim);
  publish_at_rate(server, 20, 80.0, 1);
  ASSERT_TRUE(wait_until([&] { return fast.count() == 20; }));
  expect_all_in_order(fast, 20);
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 1; }));
}

TEST(FrameServer, ClientSendingGarbageIsIgnoredThenDroppedWhenFlooding) {
  FrameServer server;  // max_input_bytes = 4096
  Reader fast(connect_to(server.port()));
  const int chatty = connect_to(server.port());
  const int flooder = connect_to(server.port());
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 3; }));
  const std::vector<char> noise(100, 'x');
  ASSERT_EQ(send(chatty, noise.data(), noise.size(), MSG_NOSIGNAL), 100);
  const std::vector<char> flood(65536, 'y');
  send(flooder, flood.data(), flood.size(), MSG_NOSIGNAL);
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_flooding == 1; }));
  publish_at_rate(server, 5);
  ASSERT_TRUE(wait_until([&] { return fast.count() == 5; }));
  expect_all_in_order(fast, 5);
  {
    Reader chatty_reader(chatty);  // takes over (and closes) the socket
    ASSERT_TRUE(wait_until([&] { return chatty_reader.count() == 5; }));
  }
  // The flooder was closed by the server: it reads EOF (or a reset).
  char byte;
  ssize_t n;
  while ((n = recv(flooder, &byte, 1, 0)) > 0) {
  }
  EXPECT_TRUE(n == 0 || errno == ECONNRESET);
  close(flooder);
}

TEST(FrameServer, ClientsBeyondTheLimitAreClosed) {
  FrameServerConfig config;
  config.max_clients = 1;
  FrameServer server(config);
  Reader first(connect_to(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.stats().clients_connected == 1; }));
  const int second = connect_to(server.port());
  char byte;
  EXPECT_EQ(recv(second, &byte, 1, 0), 0);
  close(second);
  EXPECT_EQ(server.stats().clients_rejected, 1u);
}

TEST(FrameServer, StopClosesClientsAndIsIdempotent) {
  auto server = std::make_unique<FrameServer>();
  Reader reader(connect_to(server->port()));
  ASSERT_TRUE(wait_until([&] { return server->stats().clients_connected == 1; }));
  const auto begin = Clock::now();
  server->stop();
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - begin).count(), 0.5);
  EXPECT_TRUE(wait_until([&] { return reader.closed(); }));
  server->stop();
  server.reset();
}

TEST(FrameServer, BadConfigurationAndBusyPortAreClearErrors) {
  FrameServerConfig config;
  config.bind_address = "localhost";
  EXPECT_THROW(FrameServer{config}, std::invalid_argument);
  config = {};
  config.send_queue_frames = 0;
  EXPECT_THROW(FrameServer{config}, std::invalid_argument);
  config = {};
  config.send_buffer_bytes = 16384;  // would stall every client on delayed ACKs
  EXPECT_THROW(FrameServer{config}, std::invalid_argument);
  FrameServer first;
  config = {};
  config.port = first.port();
  try {
    FrameServer second(config);
    FAIL() << "bound a busy port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(first.port())), std::string::npos) << e.what();
  }
  EXPECT_THROW(first.publish(nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace endoscan::sim
