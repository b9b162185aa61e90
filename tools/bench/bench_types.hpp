#pragma once
/// @file bench_types.hpp
/// What one transport benchmark case is, and what its two processes report back.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

#include "endoscan/core/context.hpp"
#include "endoscan/core/qos.hpp"

namespace endoscan::bench {

/// The topic every case publishes on (each case has its own pair of processes).
inline constexpr const char* kTopic = "/bench/image";

/// One camera stream of the system.
struct ImageSpec {
  std::string name;  ///< "pcle", "lap"
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::string encoding;  ///< "mono8", "bgr8"
  std::uint32_t bytes_per_pixel = 1;
  double rate_hz = 0.0;  ///< the stream's nominal rate
  std::size_t data_bytes() const {
    return static_cast<std::size_t>(width) * height * bytes_per_pixel;
  }
};

/// A QoS preset and the name it is reported under.
struct QosChoice {
  std::string name;  ///< "sensor_data", "reliable"
  core::QosProfile profile;
};

/// One measured configuration: stream, transport, QoS and timing.
struct CaseSpec {
  ImageSpec image;
  core::TransportKind transport = core::TransportKind::kShmAndUdp;
  QosChoice qos;
  double rate_hz = 0.0;      ///< 0: back to back, at most `window` messages in flight
  double duration_s = 10.0;  ///< measured part
  double warmup_s = 1.0;     ///< published first and discarded
  int window = 4;
  int domain_id = 0;
  std::uint32_t shm_segment_bytes = 0;  ///< 0: the Context's default
};

/// How a role process ended.
enum RoleStatus : std::int32_t { kRoleOk = 0, kRoleNoContext = 1, kRoleNoMatch = 2 };

/// The sender's account, written to its pipe as plain bytes.
struct SenderReport {
  std::int32_t status = kRoleOk;
  std::int64_t sent_total = 0;          ///< warm-up included
  std::int64_t first_measured_seq = 0;  ///< sequence numbers below this are warm-up
  std::int64_t measured_start_ns = 0;   ///< steady stamp of the first measured message
  std::int64_t write_failures = 0;      ///< publish() returned false
  std::int64_t window_stalls = 0;       ///< back to back: gave up waiting for the window
};

/// Precedes the receiver's records on its pipe.
struct ReceiverHeader {
  std::int32_t status = kRoleOk;
  std::int64_t record_count = 0;
};

/// One message as the receiver's callback saw it.
struct ReceiveRecord {
  std::int64_t seq = 0;
  std::int64_t latency_ns = 0;  ///< steady_ns() in the callback minus header.stamp
  std::int64_t receive_ns = 0;
  std::int64_t data_bytes = 0;
};

/// What the receiver shares with the sender through anonymous shared memory (the roles are
/// forked): readiness before the start, and progress for the back-to-back window.
struct SharedProgress {
  std::atomic<std::int64_t> highest_seq{-1};
  std::atomic<std::int64_t> received{0};
  std::atomic<std::int32_t> receiver_ready{0};
};

/// The figures of one case in one run. Counts are doubles so medians treat all alike.
struct CaseResult {
  CaseSpec spec;
  std::string error;  ///< empty when both processes ran to the end
  double sent = 0.0;
  double received = 0.0;
  double loss_pct = 100.0;
  double p50_us = 0.0;
  double p99_us = 0.0;
  double mean_us = 0.0;
  double max_us = 0.0;
  double msgs_per_s = 0.0;
  double mb_per_s = 0.0;  ///< image data bytes, 1 MB = 1e6 bytes
  double write_failures = 0.0;
  double window_stalls = 0.0;
  double bad_size = 0.0;     ///< received with a data size other than the image's
  double loopback_mb = 0.0;  ///< bytes sent on `lo` during the case (all users of lo)
};

}  // namespace endoscan::bench
