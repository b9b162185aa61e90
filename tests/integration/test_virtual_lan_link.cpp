// The virtual LAN's impaired link itself (lossy_wire, or tc netem where the kernel has it):
// datagrams between the two namespaces, unicast both ways and multicast, each Ethernet frame
// dropped with the given probability and every one delayed by the given time; a datagram split
// into IP fragments is lost when any fragment is. Needs root; skipped otherwise.
#include "virtual_lan.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

namespace {

using endoscan::test::VirtualLan;

constexpr double kLossFraction = 0.1;
constexpr double kDelayMs = 5.0;
constexpr std::uint16_t kPort = 47211;
constexpr const char* kMulticastGroup = "239.255.0.77";

/// The calling thread in another network namespace while this lives: sockets made meanwhile
/// stay there. The test is single-threaded, so nothing else runs in the wrong namespace.
class InNamespace {
 public:
  explicit InNamespace(const std::string& name) : own_(open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC)) {
    const int target = open(("/var/run/netns/" + name).c_str(), O_RDONLY | O_CLOEXEC);
    entered_ = own_ >= 0 && target >= 0 && setns(target, CLONE_NEWNET) == 0;
    if (target >= 0) close(target);
  }
  ~InNamespace() {
    if (own_ < 0) return;
    if (entered_) setns(own_, CLONE_NEWNET);
    close(own_);
  }
  InNamespace(const InNamespace&) = delete;
  InNamespace& operator=(const InNamespace&) = delete;
  bool entered() const { return entered_; }

 private:
  int own_;
  bool entered_ = false;
};

sockaddr_in address_of(const char* ip, std::uint16_t port) {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  inet_pton(AF_INET, ip, &address.sin_addr);
  return address;
}

/// A UDP socket made in namespace `name`, bound to any address on kPort when `receiver`, sending
/// multicast out of `local_ip`; joined to kMulticastGroup there when `receiver`. -1 on failure.
int udp_socket(const std::string& name, const char* local_ip, bool receiver) {
  const InNamespace inside(name);
  if (!inside.entered()) return -1;
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  const in_addr local = address_of(local_ip, 0).sin_addr;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &local, sizeof local);
  if (!receiver) return fd;
  const int buffer_bytes = 8 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &buffer_bytes, sizeof buffer_bytes);
  const sockaddr_in any = address_of("0.0.0.0", kPort);
  if (bind(fd, reinterpret_cast<const sockaddr*>(&any), sizeof any) != 0) return -1;
  ip_mreq group{};
  group.imr_multiaddr = address_of(kMulticastGroup, 0).sin_addr;
  group.imr_interface = local;
  setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &group, sizeof group);
  return fd;
}

// Realtime, as the kernel's receive stamps (SO_TIMESTAMPNS) are; the namespaces share the clock.
std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// Datagrams received and their one-way delays.
struct Delivery {
  std::size_t received = 0;
  std::vector<double> delays_ms;
  double median_ms() {
    if (delays_ms.empty()) return 0.0;
    std::sort(delays_ms.begin(), delays_ms.end());
    return delays_ms[delays_ms.size() / 2];
  }
};

/// The kernel's arrival time of the datagram recvmsg() just returned (0 if it gave none).
std::int64_t arrival_ns(msghdr* message) {
  for (cmsghdr* c = CMSG_FIRSTHDR(message); c != nullptr; c = CMSG_NXTHDR(message, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec stamp{};
    std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
    return std::int64_t{stamp.tv_sec} * 1'000'000'000 + stamp.tv_nsec;
  }
  return 0;
}

/// Everything that arrives on `fd` until it has been quiet for 0.3 s, with the kernel's arrival
/// stamps: the datagrams are read after all were sent.
Delivery receive_all(int fd) {
  Delivery delivery;
  std::vector<char> buffer(65536);
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  const timeval quiet{0, 300000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &quiet, sizeof quiet);
  const int on = 1;
  setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  for (;;) {
    iovec data{buffer.data(), buffer.size()};
    msghdr message{};
    message.msg_iov = &data;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t size = recvmsg(fd, &message, 0);
    if (size < static_cast<ssize_t>(sizeof(std::int64_t))) return delivery;
    std::int64_t sent_ns = 0;
    std::memcpy(&sent_ns, buffer.data(), sizeof sent_ns);
    ++delivery.received;
    delivery.delays_ms.push_back(1e-6 * static_cast<double>(arrival_ns(&message) - sent_ns));
  }
}

/// Sends `count` datagrams of `bytes` each (its send time first), 0.5 ms apart, then collects them.
Delivery send_and_receive(int from, int to, const sockaddr_in& destination, int count, std::size_t bytes) {
  std::vector<char> payload(bytes, 'x');
  for (int i = 0; i < count; ++i) {
    const std::int64_t sent_ns = now_ns();
    std::memcpy(payload.data(), &sent_ns, sizeof sent_ns);
    sendto(from, payload.data(), payload.size(), 0, reinterpret_cast<const sockaddr*>(&destination), sizeof destination);
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  return receive_all(to);
}

/// Until one datagram gets through (ARP resolved across the lossy link), at most 30 attempts.
bool link_is_up(int from, int to, const sockaddr_in& destination) {
  for (int attempt = 0; attempt < 30; ++attempt) {
    if (send_and_receive(from, to, destination, 1, 64).received > 0) return true;
  }
  return false;
}

/// Sockets on both PCs, closed at the end of the test.
struct Endpoints {
  int host_sender;
  int host_receiver;
  int mosaic_sender;
  int mosaic_receiver;
  ~Endpoints() {
    for (int fd : {host_sender, host_receiver, mosaic_sender, mosaic_receiver}) {
      if (fd >= 0) close(fd);
    }
  }
};

// Binomial spread of a received share over n frames, with room for the other traffic (ARP,
// IPv6 neighbour discovery) that draws from the same random sequence.
double tolerance(double share, int n) { return 5.0 * std::sqrt(share * (1.0 - share) / n) + 0.01; }

TEST(VirtualLanLink, ImpairedLinkDropsAndDelaysEveryFrameAndCarriesMulticast) {
  const std::string why = VirtualLan::unavailable_reason();
  if (!why.empty()) GTEST_SKIP() << "virtual LAN test skipped: " << why;
  VirtualLan::remove_stale();
  VirtualLan lan({1500, LOSSY_WIRE_EXE});
  const endoscan::test::HardDeadline bound(60.0, [&lan] { lan.tear_down(); });
  ASSERT_EQ(lan.error(), "");
  ASSERT_EQ(lan.impair_link(kLossFraction, kDelayMs, 7), "");
  const Endpoints sockets{udp_socket(lan.host_namespace(), VirtualLan::kHostAddress, false),
                          udp_socket(lan.host_namespace(), VirtualLan::kHostAddress, true),
                          udp_socket(lan.mosaic_namespace(), VirtualLan::kMosaicAddress, false),
                          udp_socket(lan.mosaic_namespace(), VirtualLan::kMosaicAddress, true)};
  ASSERT_GE(std::min({sockets.host_sender, sockets.host_receiver, sockets.mosaic_sender, sockets.mosaic_receiver}), 0);
  const sockaddr_in to_mosaic = address_of(VirtualLan::kMosaicAddress, kPort);
  ASSERT_TRUE(link_is_up(sockets.host_sender, sockets.mosaic_receiver, to_mosaic)) << lan.impairment_method();
  ASSERT_TRUE(link_is_up(sockets.mosaic_sender, sockets.host_receiver, address_of(VirtualLan::kHostAddress, kPort)));
  const double kept = 1.0 - kLossFraction;
  constexpr int kSmall = 1000;
  Delivery there = send_and_receive(sockets.host_sender, sockets.mosaic_receiver, to_mosaic, kSmall, 64);
  Delivery back = send_and_receive(sockets.mosaic_sender, sockets.host_receiver,
                                   address_of(VirtualLan::kHostAddress, kPort), kSmall, 64);
  Delivery multicast = send_and_receive(sockets.host_sender, sockets.mosaic_receiver,
                                        address_of(kMulticastGroup, kPort), kSmall, 64);
  // 8000 bytes leave as 6 IP fragments at MTU 1500: all six must cross.
  constexpr int kLarge = 400;
  Delivery fragmented = send_and_receive(sockets.host_sender, sockets.mosaic_receiver, to_mosaic, kLarge, 8000);
  const double kept_fragmented = std::pow(kept, 6);
  std::printf("[virtual_lan_link] %s, loss %.2f, delay %.1f ms: unicast there %zu/%d (median %.2f ms), back %zu/%d, "
              "multicast %zu/%d, 6-fragment datagrams %zu/%d (expected share %.3f)\n",
              lan.impairment_method().c_str(), kLossFraction, kDelayMs, there.received, kSmall, there.median_ms(),
              back.received, kSmall, multicast.received, kSmall, fragmented.received, kLarge, kept_fragmented);
  EXPECT_NEAR(static_cast<double>(there.received) / kSmall, kept, tolerance(kept, kSmall));
  EXPECT_NEAR(static_cast<double>(back.received) / kSmall, kept, tolerance(kept, kSmall));
  EXPECT_NEAR(static_cast<double>(multicast.received) / kSmall, kept, tolerance(kept, kSmall));
  EXPECT_NEAR(static_cast<double>(fragmented.received) / kLarge, kept_fragmented, tolerance(kept_fragmented, kLarge));
  for (Delivery* d : {&there, &back, &multicast, &fragmented}) {
    ASSERT_FALSE(d->delays_ms.empty());
    EXPECT_GE(*std::min_element(d->delays_ms.begin(), d->delays_ms.end()), kDelayMs - 0.1);
    EXPECT_LT(d->median_ms(), kDelayMs + 20.0) << "the wire holds frames far longer than asked";
  }
}

}  // namespace

namespace {

using endoscan::test::ChildProcess;

/// The environment of one PC's processes: UDP on its own address, unicast discovery to `peers`.
std::map<std::string, std::string> pc_environment(int domain, const char* address, const std::string& peers) {
  return {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ENDOSCAN_TRANSPORT", "udp"},
          {"ENDOSCAN_INTERFACES", address},           {"ROS_STATIC_PEERS", peers},
          {"ROS_LOCALHOST_ONLY", ""},                 {"ROS_AUTOMATIC_DISCOVERY_RANGE", ""}};
}

/// A talker on the host PC and `topic echo` on the mosaic PC; what the echo printed.
std::string echo_across(const VirtualLan& lan, const std::string& host_peers, const std::string& mosaic_peers,
                        double wait_s) {
  const int domain = endoscan::test::random_domain_id();
  ChildProcess talker(lan.in_namespace(lan.host_namespace(), {ENDOSCAN_EXE, "run", "talker", "-p", "rate_hz:=20"}),
                      pc_environment(domain, VirtualLan::kHostAddress, host_peers));
  ChildProcess echo(lan.in_namespace(lan.mosaic_namespace(), {ENDOSCAN_EXE, "topic", "echo", "/chatter",
                                                              "std_msgs/msg/String", "-n", "3", "--wait-s",
                                                              std::to_string(wait_s)}),
                    pc_environment(domain, VirtualLan::kMosaicAddress, mosaic_peers));
  echo.wait(wait_s + 10.0);
  return echo.output();
}

TEST(VirtualLanLink, StaticPeersFindEachOtherWhereMulticastDoesNotPass) {
  const std::string why = VirtualLan::unavailable_reason();
  if (!why.empty()) GTEST_SKIP() << "virtual LAN test skipped: " << why;
  VirtualLan::remove_stale();
  VirtualLan lan({1500, LOSSY_WIRE_EXE});
  const endoscan::test::HardDeadline bound(70.0, [&lan] { lan.tear_down(); });
  ASSERT_EQ(lan.error(), "");
  ASSERT_EQ(lan.block_multicast(), "");
  // Without peers nothing is found: the wire really carries no multicast.
  const std::string unfound = echo_across(lan, "", "", 4.0);
  EXPECT_EQ(unfound.find("hello"), std::string::npos) << unfound;
  const std::string found = echo_across(lan, VirtualLan::kMosaicAddress, VirtualLan::kHostAddress, 20.0);
  EXPECT_NE(found.find("hello"), std::string::npos) << found;
  ASSERT_EQ(lan.use_clean_link(), "");
  EXPECT_NE(lan.wire_summary().find("multicast blocked"), std::string::npos) << lan.wire_summary();
  std::printf("[virtual_lan_link] no multicast: %s\n", lan.wire_summary().c_str());
}

}  // namespace
