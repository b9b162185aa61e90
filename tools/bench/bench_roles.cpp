#include "bench_roles.hpp"

#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "endoscan/core/node.hpp"

namespace endoscan::bench {
namespace {

using sensor_msgs::msg::Image;

constexpr double kNsPerS = 1e9;
constexpr std::int64_t kMatchTimeoutNs = 15'000'000'000LL;
constexpr std::int64_t kPollNs = 5'000'000;
constexpr std::int64_t kWindowPollNs = 20'000;
// Back to back: a window that does not move for this long holds only lost messages.
constexpr std::int64_t kWindowStallNs = 50'000'000;
// After the last publish, wait for stragglers until nothing arrives for this long.
constexpr std::int64_t kDrainQuietNs = 300'000'000;
constexpr std::int64_t kDrainMaxNs = 3'000'000'000LL;
constexpr std::size_t kBackToBackReserve = 1U << 18U;

void sleep_ns(std::int64_t duration_ns) {
  std::this_thread::sleep_for(std::chrono::nanoseconds(duration_ns));
}

void sleep_until_ns(std::int64_t steady_time_ns) {
  std::this_thread::sleep_until(
      std::chrono::steady_clock::time_point(std::chrono::nanoseconds(steady_time_ns)));
}

std::int64_t to_ns(double seconds) { return static_cast<std::int64_t>(seconds * kNsPerS); }

template <class Predicate>
bool wait_until(Predicate done, std::int64_t timeout_ns) {
  const std::int64_t deadline_ns = core::steady_ns() + timeout_ns;
  while (!done()) {
    if (core::steady_ns() >= deadline_ns) return false;
    sleep_ns(kPollNs);
  }
  return true;
}

core::Status make_context(const CaseSpec& spec, const char* name,
                          std::unique_ptr<core::Context>* out) {
  core::ContextOptions options;
  options.domain_id = spec.domain_id;
  options.participant_name = name;
  options.transport.kind = spec.transport;
  options.transport.localhost_only = true;  // this machine's eth0 is watched: loopback only
  if (spec.shm_segment_bytes != 0) options.transport.shm_segment_bytes = spec.shm_segment_bytes;
  return core::Context::create(options, out);
}

Image make_image(const ImageSpec& spec) {
  Image image;
  image.width(spec.width);
  image.height(spec.height);
  image.encoding(spec.encoding);
  image.step(spec.width * spec.bytes_per_pixel);
  image.data().resize(spec.data_bytes());
  for (std::size_t i = 0; i < image.data().size(); ++i) {
    image.data()[i] = static_cast<std::uint8_t>(i * 7U);
  }
  return image;
}

std::int64_t parse_seq(const std::string& frame_id) {
  std::int64_t seq = -1;
  std::from_chars(frame_id.data(), frame_id.data() + frame_id.size(), seq);
  return seq;
}

/// Publishes one case's images on a schedule and keeps the sender's account.
class Sender {
 public:
  Sender(const CaseSpec& spec, SharedProgress* progress, core::Context& context)
      : spec_(spec),
        progress_(progress),
        node_(context, "bench_sender", core::Params("bench_sender", {})),
        publisher_(node_.create_publisher<Image>(kTopic, spec.qos.profile)),
        image_(make_image(spec.image)) {}

  bool wait_for_receiver() {
    return wait_until(
        [this] { return publisher_->matched_count() > 0 && progress_->receiver_ready.load(); },
        kMatchTimeoutNs);
  }

  void run() {
    if (spec_.rate_hz > 0.0) {
      run_at_rate();
    } else {
      run_back_to_back();
    }
    drain();
  }

  const SenderReport& report() const { return report_; }

 private:
  void publish(std::int64_t seq) {
    image_.header().frame_id(std::to_string(seq));
    const std::int64_t stamp_ns = core::steady_ns();
    image_.header().stamp(core::to_time_msg(stamp_ns));
    if (seq == report_.first_measured_seq) report_.measured_start_ns = stamp_ns;
    if (!publisher_->publish(image_)) ++report_.write_failures;
    report_.sent_total = seq + 1;
  }

  void run_at_rate() {
    const double period_ns = kNsPerS / spec_.rate_hz;
    const auto total =
        static_cast<std::int64_t>((spec_.warmup_s + spec_.duration_s) * spec_.rate_hz);
    report_.first_measured_seq = static_cast<std::int64_t>(spec_.warmup_s * spec_.rate_hz);
    const std::int64_t start_ns = core::steady_ns();
    for (std::int64_t seq = 0; seq < total; ++seq) {
      sleep_until_ns(start_ns + static_cast<std::int64_t>(static_cast<double>(seq) * period_ns));
      publish(seq);
    }
  }

  void run_back_to_back() {
    const std::int64_t measure_ns = core::steady_ns() + to_ns(spec_.warmup_s);
    const std::int64_t end_ns = measure_ns + to_ns(spec_.duration_s);
    report_.first_measured_seq = -1;
    for (std::int64_t seq = 0;; ++seq) {
      const std::int64_t now_ns = core::steady_ns();
      if (now_ns >= end_ns) break;
      if (report_.first_measured_seq < 0 && now_ns >= measure_ns) report_.first_measured_seq = seq;
      wait_for_window(seq);
      publish(seq);
    }
  }

  /// Holds `seq` back while `window` messages are in flight (sent, not yet seen).
  void wait_for_window(std::int64_t seq) {
    const std::int64_t start_ns = core::steady_ns();
    while (seq - 1 - progress_->highest_seq.load() >= spec_.window) {
      if (core::steady_ns() - start_ns >= kWindowStallNs) {
        ++report_.window_stalls;
        return;
      }
      sleep_ns(kWindowPollNs);
    }
  }

  void drain() {
    const std::int64_t last_seq = report_.sent_total - 1;
    const std::int64_t start_ns = core::steady_ns();
    std::int64_t quiet_since_ns = start_ns;
    std::int64_t received = progress_->received.load();
    while (progress_->highest_seq.load() < last_seq) {
      const std::int64_t now_ns = core::steady_ns();
      if (now_ns - start_ns > kDrainMaxNs || now_ns - quiet_since_ns > kDrainQuietNs) return;
      sleep_ns(kPollNs);
      if (progress_->received.load() != received) {
        received = progress_->received.load();
        quiet_since_ns = core::steady_ns();
      }
    }
  }

  const CaseSpec& spec_;
  SharedProgress* progress_;
  core::Node node_;
  std::shared_ptr<core::Publisher<Image>> publisher_;
  Image image_;
  SenderReport report_;
};

/// Records every image the subscription's callback (on the node's executor) receives.
class Receiver {
 public:
  Receiver(const CaseSpec& spec, SharedProgress* progress, core::Context& context)
      : progress_(progress), node_(context, "bench_receiver", core::Params("bench_receiver", {})) {
    const double total = (spec.warmup_s + spec.duration_s) * spec.rate_hz;
    records_.reserve(spec.rate_hz > 0.0 ? static_cast<std::size_t>(total) + 16U
                                        : kBackToBackReserve);
    subscription_ = node_.create_subscription<Image>(
        kTopic, spec.qos.profile, [this](const Image& image) { on_image(image); });
    node_.start();
  }

  bool wait_for_sender() {
    return wait_until([this] { return subscription_->matched_count() > 0; }, kMatchTimeoutNs);
  }

  /// Stops callbacks; the records are complete afterwards.
  std::vector<ReceiveRecord> stop_and_take() {
    node_.stop();
    return std::move(records_);
  }

 private:
  void on_image(const Image& image) {
    const std::int64_t now_ns = core::steady_ns();
    const std::int64_t seq = parse_seq(image.header().frame_id());
    const std::int64_t latency_ns = now_ns - core::from_time_msg(image.header().stamp());
    records_.push_back({seq, latency_ns, now_ns, static_cast<std::int64_t>(image.data().size())});
    if (seq > progress_->highest_seq.load()) progress_->highest_seq.store(seq);
    progress_->received.fetch_add(1);
  }

  SharedProgress* progress_;
  core::Node node_;
  std::vector<ReceiveRecord> records_;
  std::shared_ptr<core::Subscription<Image>> subscription_;
};

void wait_for_eof(int fd) {
  char byte = 0;
  for (;;) {
    const ssize_t got = read(fd, &byte, 1);
    if (got == 0 || (got < 0 && errno != EINTR)) return;
  }
}

bool write_receiver_report(int fd, RoleStatus status, const std::vector<ReceiveRecord>& records) {
  ReceiverHeader header;
  header.status = status;
  header.record_count = static_cast<std::int64_t>(records.size());
  return write_all(fd, &header, sizeof(header)) &&
         write_all(fd, records.data(), records.size() * sizeof(ReceiveRecord));
}

}  // namespace

bool write_all(int fd, const void* bytes, std::size_t size) {
  const auto* cursor = static_cast<const char*>(bytes);
  while (size > 0) {
    const ssize_t written = write(fd, cursor, size);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) return false;
    cursor += written;
    size -= static_cast<std::size_t>(written);
  }
  return true;
}

int run_sender(const CaseSpec& spec, SharedProgress* progress, int report_fd) {
  prctl(PR_SET_TIMERSLACK, 1UL);  // the schedule and the window poll want precise sleeps
  SenderReport report;
  std::unique_ptr<core::Context> context;
  if (!make_context(spec, "bench_sender", &context)) {
    report.status = kRoleNoContext;
  } else {
    Sender sender(spec, progress, *context);
    if (sender.wait_for_receiver()) sender.run();
    report = sender.report();
    if (report.sent_total == 0) report.status = kRoleNoMatch;
  }
  const bool written = write_all(report_fd, &report, sizeof(report));
  return written && report.status == kRoleOk ? 0 : 1;
}

int run_receiver(const CaseSpec& spec, SharedProgress* progress, int control_fd, int report_fd) {
  std::unique_ptr<core::Context> context;
  if (!make_context(spec, "bench_receiver", &context)) {
    write_receiver_report(report_fd, kRoleNoContext, {});
    return 1;
  }
  Receiver receiver(spec, progress, *context);
  const RoleStatus status = receiver.wait_for_sender() ? kRoleOk : kRoleNoMatch;
  if (status == kRoleOk) progress->receiver_ready.store(1);
  wait_for_eof(control_fd);
  const bool written = write_receiver_report(report_fd, status, receiver.stop_and_take());
  return written && status == kRoleOk ? 0 : 1;
}

}  // namespace endoscan::bench
