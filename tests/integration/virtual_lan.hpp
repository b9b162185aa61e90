#pragma once
/// @file virtual_lan.hpp
/// Test support: two "PCs" (network namespaces) on one Ethernet link through a third "wire"
/// namespace, the link clean or impaired (loss and delay each way), removed afterwards.

#include "child_process.hpp"

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace endoscan::test {

/// Runs `argv` (argv[0] absolute) to its end, at most `timeout_s`; the exit code (-1 when it
/// had to be stopped) and, when `output` is given, what it printed.
int run_command(const std::vector<std::string>& argv, std::string* output = nullptr, double timeout_s = 10.0);

/// A system program (ip, tc) by absolute path from the usual sbin and bin folders; empty if none.
std::string system_program(const std::string& name);

/// The host PC and the mosaic PC as two network namespaces, each with one veth whose other end
/// lies in a third, the wire. The wire is a kernel bridge (a clean link) or impaired: tc netem
/// on the two PCs' veths where the kernel has netem, else the lossy_wire program forwarding
/// frames between the wire's two ends in userspace. Names carry this process's PID, so that
/// parallel runs do not collide, and remove_stale() clears those of runs that were killed.
/// tear_down() (also the destructor) ends every process left in the namespaces and deletes
/// them; it may be called from another thread (a watchdog), and more than once.
class VirtualLan {
 public:
  static constexpr const char* kHostAddress = "10.213.0.1";
  static constexpr const char* kMosaicAddress = "10.213.0.2";

  struct Options {
    int mtu_bytes = 1500;
    std::string lossy_wire_exe;  ///< absolute path of the lossy_wire program
    /// The PCs' IP reassembly tuned as docs/deployment.md says (ipfrag_time 1 s, 128 MiB).
    bool tune_reassembly = true;
  };

  /// Why a virtual LAN cannot be made here (not root, `ip netns` refused); empty if it can.
  static std::string unavailable_reason();
  /// Deletes the namespaces (and ends the processes) of earlier runs whose process is gone.
  static void remove_stale();

  explicit VirtualLan(Options options);
  ~VirtualLan();
  VirtualLan(const VirtualLan&) = delete;
  VirtualLan& operator=(const VirtualLan&) = delete;

  /// Empty once the namespaces and the clean link are up, else what failed.
  const std::string& error() const { return error_; }
  const std::string& host_namespace() const { return host_; }
  const std::string& mosaic_namespace() const { return mosaic_; }
  /// `argv` run inside a namespace (through `ip netns exec`).
  std::vector<std::string> in_namespace(const std::string& name, const std::vector<std::string>& argv) const;

  /// The wire as a kernel bridge. Empty on success, else what failed.
  std::string use_clean_link();
  /// Loss and delay, each way. Empty on success, else what failed.
  std::string impair_link(double loss_fraction, double delay_ms, std::uint64_t seed);
  /// A network that carries no multicast (lossy_wire --drop-multicast), from the clean link:
  /// DDS discovery then needs ROS_STATIC_PEERS. Empty on success, else what failed.
  std::string block_multicast();
  /// "tc netem" or "lossy_wire (userspace)": what impair_link() used; empty before.
  const std::string& impairment_method() const { return impairment_method_; }
  /// lossy_wire's own counts from its last run (its final line); empty if it did not run.
  const std::string& wire_summary() const { return wire_summary_; }

  void tear_down();

 private:
  std::string run_in(const std::string& name, const std::vector<std::string>& argv);
  std::string set_up();
  std::string tune_reassembly(const std::string& name);
  bool netem_available();
  std::string start_wire(const std::vector<std::string>& arguments);
  void stop_wire();

  Options options_;
  std::string ip_;
  std::string host_;
  std::string mosaic_;
  std::string wire_;
  std::string error_;
  std::string impairment_method_;
  std::string wire_summary_;
  bool netem_on_ = false;
  std::unique_ptr<ChildProcess> wire_process_;
  std::mutex tear_down_mutex_;
  bool torn_down_ = false;
};

/// A fixed bound on a test's time, below its ctest TIMEOUT: ctest kills a test that overruns
/// with SIGKILL, which runs no destructor and would leave namespaces and processes behind.
/// When the bound passes first, `on_expiry` runs (the cleanup) on the guard's thread, and the
/// process exits with status 1 after saying so.
class HardDeadline {
 public:
  HardDeadline(double bound_s, std::function<void()> on_expiry);
  ~HardDeadline();
  HardDeadline(const HardDeadline&) = delete;
  HardDeadline& operator=(const HardDeadline&) = delete;

 private:
  std::mutex mutex_;
  std::condition_variable done_;
  bool finished_ = false;
  std::thread thread_;
};

}  // namespace endoscan::test
