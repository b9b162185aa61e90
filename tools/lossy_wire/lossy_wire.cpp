// lossy_wire: an impaired Ethernet link in userspace, for kernels without tc netem. Two
// interfaces (the wire-side ends of two veth pairs, say) are joined by this program, which
// forwards every frame from each to the other (unicast, multicast, broadcast, ARP alike),
// dropping a given fraction and delaying the rest by a fixed time, each way. Runs until SIGINT
// or SIGTERM, or --max-run-s (so that a test killed mid-way leaves no forwarder behind), then
// prints one line of counts per direction. --drop-multicast makes it a network without
// multicast, where DDS discovery needs ROS_STATIC_PEERS.
#include "impairment.hpp"

#include <CLI/CLI.hpp>

#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <arpa/inet.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

namespace {

using endoscan::lossy_wire::Clock;
using endoscan::lossy_wire::Impairment;

// A whole 64 KiB IP datagram fits one frame at veth's largest MTU (65535); add the Ethernet and
// VLAN headers and the virtio-net header that PACKET_VNET_HDR puts in front.
constexpr std::size_t kMaxFrameBytes = 65535 + 64;
// Camera images arrive as bursts of hundreds of frames: the kernel's default socket buffer
// (208 KiB) would drop some of them on top of the loss asked for.
constexpr int kSocketBufferBytes = 32 << 20;
// How often an idle direction looks at the stop flag.
constexpr auto kIdlePoll = std::chrono::milliseconds(50);
// Frames taken from the socket before the due ones are sent, so a burst does not delay them.
constexpr int kReceiveBatch = 64;
constexpr int kNiceness = -10;

struct Options {
  std::string interface_a;
  std::string interface_b;
  double loss_fraction = 0.0;
  double delay_ms = 0.0;
  std::uint64_t seed = 1;
  double max_run_s = 600.0;
  bool drop_multicast = false;  ///< a network that carries no multicast (discovery by ROS_STATIC_PEERS only)
};

// The destination MAC address is multicast (its group bit set) but not broadcast: ARP keeps working.
bool is_multicast(const std::vector<std::uint8_t>& frame) {
  // struct virtio_net_hdr (linux/virtio_net.h, which does not compile as C++) is 10 bytes.
  constexpr std::size_t kDestination = 10;
  if (frame.size() < kDestination + ETH_ALEN || (frame[kDestination] & 0x01U) == 0) return false;
  return !std::all_of(frame.begin() + kDestination, frame.begin() + kDestination + ETH_ALEN,
                      [](std::uint8_t byte) { return byte == 0xFF; });
}

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error(what + ": " + std::strerror(errno));
}

void set_option(int fd, int level, int name, int value, const std::string& what) {
  if (setsockopt(fd, level, name, &value, sizeof value) != 0) fail(what);
}

/// A raw packet socket on one interface that sees every frame arriving there and sends frames
/// out of it. The virtio-net header keeps the checksum-offload state of each frame: a veth's
/// locally sent UDP datagrams carry only a partial checksum, which the receiving host would
/// reject if the frame were re-sent as plain bytes.
class Port {
 public:
  explicit Port(const std::string& interface) : name_(interface) {
    fd_ = socket(AF_PACKET, SOCK_RAW | SOCK_CLOEXEC, htons(ETH_P_ALL));
    if (fd_ < 0) fail("socket(AF_PACKET) for " + interface + " (needs root or CAP_NET_RAW)");
    const unsigned index = if_nametoindex(interface.c_str());
    if (index == 0) fail("interface " + interface);
    set_option(fd_, SOL_PACKET, PACKET_VNET_HDR, 1, "PACKET_VNET_HDR on " + interface);
    set_option(fd_, SOL_PACKET, PACKET_IGNORE_OUTGOING, 1, "PACKET_IGNORE_OUTGOING on " + interface);
    set_option(fd_, SOL_SOCKET, SO_RCVBUFFORCE, kSocketBufferBytes, "SO_RCVBUFFORCE on " + interface);
    set_option(fd_, SOL_SOCKET, SO_SNDBUFFORCE, kSocketBufferBytes, "SO_SNDBUFFORCE on " + interface);
    sockaddr_ll address{};
    address.sll_family = AF_PACKET;
    address.sll_protocol = htons(ETH_P_ALL);
    address.sll_ifindex = static_cast<int>(index);
    if (bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) fail("bind to " + interface);
    // Frames for the other side's MAC address arrive here too: that is what a wire carries.
    packet_mreq promiscuous{};
    promiscuous.mr_ifindex = static_cast<int>(index);
    promiscuous.mr_type = PACKET_MR_PROMISC;
    if (setsockopt(fd_, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &promiscuous, sizeof promiscuous) != 0) {
      fail("promiscuous mode on " + interface);
    }
  }
  ~Port() {
    if (fd_ >= 0) close(fd_);
  }
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;

  int fd() const { return fd_; }
  const std::string& name() const { return name_; }
  /// Frames the kernel dropped because this socket's buffer was full, since the last call.
  unsigned kernel_drops() const {
    tpacket_stats stats{};
    socklen_t size = sizeof stats;
    return getsockopt(fd_, SOL_PACKET, PACKET_STATISTICS, &stats, &size) == 0 ? stats.tp_drops : 0;
  }

 private:
  std::string name_;
  int fd_ = -1;
};

/// One direction of the wire: frames from `in` through an Impairment to `out`, on a thread of
/// its own. Sending never blocks on the other direction; a frame the kernel refuses to send is
/// counted, not retried (a real wire would not retry either).
class Direction {
 public:
  Direction(const Port& in, const Port& out, const Options& options, std::uint64_t seed)
      : in_(in),
        out_(out),
        drop_multicast_(options.drop_multicast),
        impairment_(options.loss_fraction,
                    std::chrono::nanoseconds(std::llround(options.delay_ms * 1e6)), seed) {}

  void run(const std::atomic<bool>& stop) {
    while (!stop.load()) {
      pollfd readable{in_.fd(), POLLIN, 0};
      const timespec timeout = poll_timeout();
      if (ppoll(&readable, 1, &timeout, nullptr) > 0) receive_batch();
      send_due();
    }
  }

  std::string summary() const {
    char line[256];
    const double offered = static_cast<double>(impairment_.offered());
    std::snprintf(line, sizeof line,
                  "%s -> %s: %llu frames, %llu dropped (%.2f %%), %llu sent, %llu send errors, %llu multicast blocked",
                  in_.name().c_str(), out_.name().c_str(), static_cast<unsigned long long>(impairment_.offered()),
                  static_cast<unsigned long long>(impairment_.dropped()),
                  offered > 0 ? 100.0 * static_cast<double>(impairment_.dropped()) / offered : 0.0,
                  static_cast<unsigned long long>(sent_), static_cast<unsigned long long>(send_errors_),
                  static_cast<unsigned long long>(multicast_blocked_));
    return line;
  }

 private:
  timespec poll_timeout() const {
    auto wait = std::chrono::nanoseconds(kIdlePoll);
    if (const auto due = impairment_.next_due()) {
      wait = std::max(std::chrono::nanoseconds(0), std::min(wait, std::chrono::nanoseconds(*due - Clock::now())));
    }
    const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(wait);
    return {static_cast<time_t>(seconds.count()), static_cast<long>((wait - seconds).count())};
  }

  void receive_batch() {
    for (int i = 0; i < kReceiveBatch; ++i) {
      buffer_.resize(kMaxFrameBytes);
      const ssize_t size = recv(in_.fd(), buffer_.data(), buffer_.size(), MSG_DONTWAIT);
      if (size <= 0) return;
      buffer_.resize(static_cast<std::size_t>(size));
      if (drop_multicast_ && is_multicast(buffer_)) {
        ++multicast_blocked_;
        continue;
      }
      impairment_.offer(buffer_, Clock::now());
    }
  }

  void send_due() {
    while (auto frame = impairment_.pop_due(Clock::now())) {
      if (send(out_.fd(), frame->bytes.data(), frame->bytes.size(), 0) < 0) {
        ++send_errors_;
      } else {
        ++sent_;
      }
    }
  }

  const Port& in_;
  const Port& out_;
  bool drop_multicast_;
  Impairment impairment_;
  std::vector<std::uint8_t> buffer_;
  std::uint64_t sent_ = 0;
  std::uint64_t send_errors_ = 0;
  std::uint64_t multicast_blocked_ = 0;
};

/// Waits for SIGINT or SIGTERM, at most `max_run_s`; the signals are blocked in every thread.
void wait_for_stop(double max_run_s) {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  const double whole_s = std::floor(max_run_s);
  const timespec bound{static_cast<time_t>(whole_s), static_cast<long>((max_run_s - whole_s) * 1e9)};
  while (sigtimedwait(&signals, nullptr, &bound) < 0 && errno == EINTR) {
  }
}

int forward(const Options& options) {
  // A wire takes no CPU from the machines it joins: ahead of the busy processes it stands
  // between, its own socket does not overflow and add loss beyond the one asked for (seen on
  // 2 cores with builds running beside: 28000 frames). Without the privilege it runs as it is.
  setpriority(PRIO_PROCESS, 0, kNiceness);
  const Port a(options.interface_a);
  const Port b(options.interface_b);
  Direction a_to_b(a, b, options, options.seed);
  Direction b_to_a(b, a, options, options.seed + 1);
  std::atomic<bool> stop{false};
  std::thread forward_thread([&] { a_to_b.run(stop); });
  std::thread back_thread([&] { b_to_a.run(stop); });
  std::printf("lossy_wire: forwarding %s <-> %s, loss %.4f, delay %.3f ms each way, seed %llu%s\n",
              a.name().c_str(), b.name().c_str(), options.loss_fraction, options.delay_ms,
              static_cast<unsigned long long>(options.seed), options.drop_multicast ? ", no multicast" : "");
  std::fflush(stdout);
  wait_for_stop(options.max_run_s);
  stop = true;
  forward_thread.join();
  back_thread.join();
  std::printf("lossy_wire: %s; %s; kernel socket drops %u + %u\n", a_to_b.summary().c_str(),
              b_to_a.summary().c_str(), a.kernel_drops(), b.kernel_drops());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app("Forward Ethernet frames between two interfaces, dropping and delaying some, each way");
  app.add_option("interface_a", options.interface_a, "One end")->required();
  app.add_option("interface_b", options.interface_b, "The other end")->required();
  app.add_option("--loss-fraction", options.loss_fraction, "Share of frames dropped, each way")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--delay-ms", options.delay_ms, "Delay of every frame, each way, ms")->check(CLI::Range(0.0, 10000.0));
  app.add_option("--seed", options.seed, "Seed of the loss (the way back uses seed + 1)");
  app.add_option("--max-run-s", options.max_run_s, "Stop by itself after this long, s")->check(CLI::Range(0.1, 86400.0));
  app.add_flag("--drop-multicast", options.drop_multicast, "Carry no multicast frames (broadcast still passes)");
  CLI11_PARSE(app, argc, argv);
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);  // before the threads: they inherit it
  try {
    return forward(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lossy_wire: %s\n", e.what());
    return 1;
  }
}
