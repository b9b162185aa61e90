#include "virtual_lan.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <sstream>
#include <thread>

namespace endoscan::test {
namespace {

constexpr const char* kPrefix = "esl";   // endoscan LAN: esl<pid>h, esl<pid>m, esl<pid>w
constexpr const char* kHostLink = "hpc0";
constexpr const char* kMosaicLink = "mpc0";
constexpr const char* kWireHostEnd = "wh0";
constexpr const char* kWireMosaicEnd = "wm0";
constexpr const char* kBridge = "wbr0";
constexpr double kProcessGraceS = 5.0;

std::vector<pid_t> namespace_pids(const std::string& ip, const std::string& name) {
  std::string output;
  run_command({ip, "netns", "pids", name}, &output);
  std::vector<pid_t> pids;
  std::istringstream lines(output);
  for (long pid = 0; lines >> pid;) pids.push_back(static_cast<pid_t>(pid));
  return pids;
}

// Every process still in the namespace is one this test started there (a launch and its
// children, a probe, the wire): the namespace holds nothing else.
void end_processes_in(const std::string& ip, const std::string& name) {
  // Each look runs `ip`: every 100 ms is often enough.
  const auto emptied = [&] {
    if (namespace_pids(ip, name).empty()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return false;
  };
  for (pid_t pid : namespace_pids(ip, name)) kill(pid, SIGTERM);
  if (wait_until(emptied, kProcessGraceS)) return;
  for (pid_t pid : namespace_pids(ip, name)) kill(pid, SIGKILL);
  wait_until(emptied, kProcessGraceS);
}

void remove_namespace(const std::string& ip, const std::string& name) {
  end_processes_in(ip, name);
  run_command({ip, "netns", "del", name});
}

bool process_alive(pid_t pid) { return kill(pid, 0) == 0 || errno != ESRCH; }

std::string percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f%%", 100.0 * fraction);
  return text;
}

std::string milliseconds(double value_ms) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3fms", value_ms);
  return text;
}

}  // namespace

int run_command(const std::vector<std::string>& argv, std::string* output, double timeout_s) {
  ChildProcess process(argv);
  const int code = process.wait(timeout_s);
  if (code < 0) process.stop(1.0);
  if (output != nullptr) *output = process.output();
  return code;
}

std::string system_program(const std::string& name) {
  for (const char* dir : {"/usr/sbin/", "/sbin/", "/usr/bin/", "/bin/"}) {
    std::string path = dir + name;
    if (access(path.c_str(), X_OK) == 0) return path;
  }
  return "";
}

std::string VirtualLan::unavailable_reason() {
  if (geteuid() != 0) return "needs root (network namespaces and veth pairs)";
  const std::string ip = system_program("ip");
  if (ip.empty()) return "no ip program (iproute2)";
  const std::string probe = std::string(kPrefix) + std::to_string(getpid()) + "probe";
  std::string output;
  if (run_command({ip, "netns", "add", probe}, &output) != 0) return "`ip netns add` is not permitted here: " + output;
  run_command({ip, "netns", "del", probe});
  return "";
}

void VirtualLan::remove_stale() {
  const std::string ip = system_program("ip");
  std::string output;
  if (ip.empty() || run_command({ip, "netns", "list"}, &output) != 0) return;
  const std::regex ours(std::string("^") + kPrefix + "([0-9]+)(h|m|w|probe)$");
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    const std::string name = line.substr(0, line.find(' '));
    std::smatch match;
    if (!std::regex_match(name, match, ours)) continue;
    const pid_t owner = static_cast<pid_t>(std::stol(match[1].str()));
    if (owner != getpid() && !process_alive(owner)) remove_namespace(ip, name);
  }
}

VirtualLan::VirtualLan(Options options) : options_(std::move(options)), ip_(system_program("ip")) {
  const std::string stem = kPrefix + std::to_string(getpid());
  host_ = stem + "h";
  mosaic_ = stem + "m";
  wire_ = stem + "w";
  error_ = set_up();
}

VirtualLan::~VirtualLan() { tear_down(); }

std::vector<std::string> VirtualLan::in_namespace(const std::string& name, const std::vector<std::string>& argv) const {
  std::vector<std::string> full = {ip_, "netns", "exec", name};
  full.insert(full.end(), argv.begin(), argv.end());
  return full;
}

// `ip -n <namespace> <argv...>`; empty on success, else the command and what it said.
std::string VirtualLan::run_in(const std::string& name, const std::vector<std::string>& argv) {
  std::vector<std::string> full = {ip_, "-n", name};
  full.insert(full.end(), argv.begin(), argv.end());
  std::string output;
  if (run_command(full, &output) == 0) return "";
  std::string command;
  for (const auto& word : full) command += word + " ";
  return command + "failed: " + output;
}

std::string VirtualLan::set_up() {
  const std::string mtu = std::to_string(options_.mtu_bytes);
  for (const std::string& name : {host_, mosaic_, wire_}) {
    std::string output;
    if (run_command({ip_, "netns", "add", name}, &output) != 0) return "ip netns add " + name + ": " + output;
    if (auto e = run_in(name, {"link", "set", "dev", "lo", "up"}); !e.empty()) return e;
  }
  const std::vector<std::vector<std::string>> steps = {
      {"link", "add", kHostLink, "netns", host_, "type", "veth", "peer", "name", kWireHostEnd, "netns", wire_},
      {"link", "add", kMosaicLink, "netns", mosaic_, "type", "veth", "peer", "name", kWireMosaicEnd, "netns", wire_}};
  for (const auto& step : steps) {
    if (auto e = run_in(host_, step); !e.empty()) return e;
  }
  const std::vector<std::pair<std::string, std::vector<std::string>>> configuration = {
      {host_, {"addr", "add", std::string(kHostAddress) + "/24", "dev", kHostLink}},
      {mosaic_, {"addr", "add", std::string(kMosaicAddress) + "/24", "dev", kMosaicLink}},
      {host_, {"link", "set", "dev", kHostLink, "mtu", mtu, "up"}},
      {mosaic_, {"link", "set", "dev", kMosaicLink, "mtu", mtu, "up"}},
      {wire_, {"link", "set", "dev", kWireHostEnd, "mtu", mtu, "up"}},
      {wire_, {"link", "set", "dev", kWireMosaicEnd, "mtu", mtu, "up"}},
      // DDS discovery sends to 239.255.0.1: without a route for it the send fails.
      {host_, {"route", "add", "default", "dev", kHostLink}},
      {mosaic_, {"route", "add", "default", "dev", kMosaicLink}},
      // Snooping would drop the discovery multicast until an IGMP querier appears: none does.
      {wire_, {"link", "add", "name", kBridge, "type", "bridge", "mcast_snooping", "0"}},
      {wire_, {"link", "set", "dev", kBridge, "up"}}};
  for (const auto& [name, step] : configuration) {
    if (auto e = run_in(name, step); !e.empty()) return e;
  }
  for (const std::string& name : {host_, mosaic_}) {
    if (auto e = options_.tune_reassembly ? tune_reassembly(name) : ""; !e.empty()) return e;
  }
  return use_clean_link();
}

// Each namespace has its own IP reassembly settings. With the defaults (30 s, 4 MiB) the
// fragments of datagrams that lost one fill the queue within a second on a lossy link, and
// from then on every fragmented datagram is dropped: the pCLE frames stop altogether.
std::string VirtualLan::tune_reassembly(const std::string& name) {
  std::string output;
  const std::string commands = "echo 1 > /proc/sys/net/ipv4/ipfrag_time && "
                               "echo 134217728 > /proc/sys/net/ipv4/ipfrag_high_thresh";
  if (run_command(in_namespace(name, {system_program("sh"), "-c", commands}), &output) == 0) return "";
  return "tuning IP reassembly in " + name + ": " + output;
}

std::string VirtualLan::use_clean_link() {
  stop_wire();
  if (netem_on_) {
    run_command(in_namespace(host_, {system_program("tc"), "qdisc", "del", "dev", kHostLink, "root"}));
    run_command(in_namespace(mosaic_, {system_program("tc"), "qdisc", "del", "dev", kMosaicLink, "root"}));
    netem_on_ = false;
  }
  for (const char* end : {kWireHostEnd, kWireMosaicEnd}) {
    if (auto e = run_in(wire_, {"link", "set", "dev", end, "master", kBridge}); !e.empty()) return e;
  }
  return "";
}

bool VirtualLan::netem_available() {
  const std::string tc = system_program("tc");
  if (tc.empty()) return false;
  if (run_command(in_namespace(wire_, {tc, "qdisc", "add", "dev", "lo", "root", "netem", "delay", "1ms"})) != 0) {
    return false;
  }
  run_command(in_namespace(wire_, {tc, "qdisc", "del", "dev", "lo", "root"}));
  return true;
}

std::string VirtualLan::impair_link(double loss_fraction, double delay_ms, std::uint64_t seed) {
  if (netem_available()) {
    impairment_method_ = "tc netem";
    const std::string tc = system_program("tc");
    // A queue long enough for a camera image's burst of fragments held for the delay.
    for (const auto& [name, link] : {std::pair{host_, kHostLink}, std::pair{mosaic_, kMosaicLink}}) {
      std::string output;
      const auto argv = in_namespace(name, {tc, "qdisc", "add", "dev", link, "root", "netem", "limit", "100000",
                                            "loss", percent(loss_fraction), "delay", milliseconds(delay_ms)});
      if (run_command(argv, &output) != 0) return "tc netem on " + name + ": " + output;
    }
    netem_on_ = true;
    return "";
  }
  impairment_method_ = "lossy_wire (userspace)";
  return start_wire({"--loss-fraction", std::to_string(loss_fraction), "--delay-ms", std::to_string(delay_ms), "--seed",
                     std::to_string(seed)});
}

std::string VirtualLan::block_multicast() {
  if (netem_on_ || wire_process_) return "block_multicast() needs the clean link first";
  return start_wire({"--drop-multicast"});
}

// lossy_wire between the wire's two ends, in place of the bridge.
std::string VirtualLan::start_wire(const std::vector<std::string>& arguments) {
  for (const char* end : {kWireHostEnd, kWireMosaicEnd}) {
    if (auto e = run_in(wire_, {"link", "set", "dev", end, "nomaster"}); !e.empty()) return e;
  }
  std::vector<std::string> argv = {options_.lossy_wire_exe, kWireHostEnd, kWireMosaicEnd, "--max-run-s", "900"};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
  wire_process_ = std::make_unique<ChildProcess>(in_namespace(wire_, argv));
  const bool forwarding = wait_until(
      [&] { return wire_process_->output().find("lossy_wire: forwarding") != std::string::npos || !wire_process_->running(); },
      10.0);
  if (!forwarding || !wire_process_->running()) return "lossy_wire did not start: " + wire_process_->output();
  return "";
}

void VirtualLan::stop_wire() {
  if (!wire_process_) return;
  wire_process_->signal(SIGTERM);
  wire_process_->wait(kProcessGraceS);
  const std::string output = wire_process_->output();
  const auto last = output.rfind("lossy_wire: wh0");
  wire_summary_ = last == std::string::npos ? output : output.substr(last, output.find('\n', last) - last);
  wire_process_.reset();
}

void VirtualLan::tear_down() {
  std::lock_guard<std::mutex> lock(tear_down_mutex_);
  if (torn_down_) return;
  torn_down_ = true;
  if (ip_.empty()) return;
  for (const std::string& name : {host_, mosaic_, wire_}) remove_namespace(ip_, name);
}

HardDeadline::HardDeadline(double bound_s, std::function<void()> on_expiry)
    : thread_([this, bound_s, on_expiry = std::move(on_expiry)] {
        std::unique_lock<std::mutex> lock(mutex_);
        if (done_.wait_for(lock, std::chrono::duration<double>(bound_s), [this] { return finished_; })) return;
        std::fprintf(stderr, "HardDeadline: the test's %.0f s bound passed: cleaning up and exiting\n", bound_s);
        on_expiry();
        std::_Exit(1);
      }) {}

HardDeadline::~HardDeadline() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
  }
  done_.notify_all();
  thread_.join();
}

}  // namespace endoscan::test
