#include "bench_process.hpp"

#include <dirent.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_roles.hpp"
#include "bench_stats.hpp"
#include "endoscan/core/clock.hpp"

namespace endoscan::bench {
namespace {

constexpr double kSenderSlackS = 40.0;  // set-up, matching, drain, tear-down
constexpr double kReceiverTimeoutS = 20.0;
constexpr std::int64_t kNsPerS = 1'000'000'000LL;
constexpr std::size_t kReadChunkBytes = 1U << 16U;
constexpr double kBytesPerMb = 1e6;
constexpr int kTxBytesColumn = 9;  // in /proc/net/dev, after the interface name

struct Pipe {
  int read_fd = -1;
  int write_fd = -1;
};

Pipe make_pipe() {
  int fds[2] = {-1, -1};
  if (pipe(fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  return {fds[0], fds[1]};
}

void close_fd(int* fd) {
  if (*fd >= 0) close(*fd);
  *fd = -1;
}

/// The receiver-to-sender progress block, in memory both forked children share.
class SharedBlock {
 public:
  SharedBlock() {
    void* memory = mmap(nullptr, sizeof(SharedProgress), PROT_READ | PROT_WRITE,
                        MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (memory == MAP_FAILED) {
      throw std::runtime_error(std::string("mmap: ") + std::strerror(errno));
    }
    progress_ = new (memory) SharedProgress();
  }
  ~SharedBlock() {
    progress_->~SharedProgress();
    munmap(progress_, sizeof(SharedProgress));
  }
  SharedBlock(const SharedBlock&) = delete;
  SharedBlock& operator=(const SharedBlock&) = delete;
  SharedProgress* get() const { return progress_; }

 private:
  SharedProgress* progress_ = nullptr;
};

/// Forks a child that closes every fd in `close_fds`, runs `body` and exits with its code
/// without running the parent's exit handlers.
pid_t spawn(const std::vector<int>& close_fds, const std::function<int()>& body) {
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid > 0) return pid;
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the benchmark
  for (int fd : close_fds) close(fd);
  int code = 1;
  try {
    code = body();
  } catch (const std::exception& error) {
    std::fprintf(stderr, "bench child: %s\n", error.what());
  }
  std::fflush(nullptr);
  _exit(code);
}

/// Reads `fd` to end of file; false when `timeout_s` passes first.
bool read_to_eof(int fd, double timeout_s, std::vector<char>* out) {
  const std::int64_t deadline_ns =
      core::steady_ns() + static_cast<std::int64_t>(timeout_s * kNsPerS);
  std::vector<char> chunk(kReadChunkBytes);
  for (;;) {
    const std::int64_t left_ms = (deadline_ns - core::steady_ns()) / 1'000'000;
    if (left_ms <= 0) return false;
    pollfd poll_fd{fd, POLLIN, 0};
    if (poll(&poll_fd, 1, static_cast<int>(left_ms)) < 0 && errno != EINTR) return false;
    if (poll_fd.revents == 0) continue;
    const ssize_t got = read(fd, chunk.data(), chunk.size());
    if (got == 0) return true;
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) return false;
    out->insert(out->end(), chunk.data(), chunk.data() + got);
  }
}

void reap(pid_t pid, bool kill_first) {
  if (kill_first) kill(pid, SIGKILL);
  while (waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
  }
}

/// Bytes sent on `lo` so far, from /proc/net/dev (this process's network namespace).
double loopback_tx_mb() {
  std::ifstream file("/proc/net/dev");
  for (std::string line; std::getline(file, line);) {
    std::istringstream fields(line);
    std::string name;
    fields >> name;
    if (name != "lo:") continue;
    double value = 0.0;
    for (int column = 0; column < kTxBytesColumn; ++column) fields >> value;
    return value / kBytesPerMb;
  }
  return 0.0;
}

bool parse_sender(const std::vector<char>& bytes, SenderReport* out) {
  if (bytes.size() != sizeof(SenderReport)) return false;
  std::memcpy(out, bytes.data(), sizeof(SenderReport));
  return true;
}

bool parse_receiver(const std::vector<char>& bytes, ReceiverHeader* header,
                    std::vector<ReceiveRecord>* records) {
  if (bytes.size() < sizeof(ReceiverHeader)) return false;
  std::memcpy(header, bytes.data(), sizeof(ReceiverHeader));
  const auto count = static_cast<std::size_t>(header->record_count);
  if (bytes.size() != sizeof(ReceiverHeader) + count * sizeof(ReceiveRecord)) return false;
  records->resize(count);
  std::memcpy(records->data(), bytes.data() + sizeof(ReceiverHeader),
              count * sizeof(ReceiveRecord));
  return true;
}

const char* describe_status(std::int32_t status) {
  switch (status) {
    case kRoleOk:
      return "ok";
    case kRoleNoContext:
      return "could not create the DDS participant";
    case kRoleNoMatch:
      return "publisher and subscription did not match";
    default:
      return "unknown status";
  }
}

/// The two children of a case and the pipes to them.
struct CaseProcesses {
  Pipe control;        ///< parent -> receiver: end of file means stop
  Pipe from_receiver;  ///< receiver's records
  Pipe from_sender;    ///< sender's report
  pid_t receiver = -1;
  pid_t sender = -1;

  std::vector<int> all_fds() const {
    return {control.read_fd,        control.write_fd,    from_receiver.read_fd,
            from_receiver.write_fd, from_sender.read_fd, from_sender.write_fd};
  }
  std::vector<int> all_but(std::initializer_list<int> keep) const {
    std::vector<int> fds = all_fds();
    fds.erase(std::remove_if(
                  fds.begin(), fds.end(),
                  [&](int fd) { return std::find(keep.begin(), keep.end(), fd) != keep.end(); }),
              fds.end());
    return fds;
  }
};

void start_children(const CaseSpec& spec, SharedProgress* progress, CaseProcesses* p) {
  p->control = make_pipe();
  p->from_receiver = make_pipe();
  p->from_sender = make_pipe();
  const int control_fd = p->control.read_fd;
  const int records_fd = p->from_receiver.write_fd;
  const int report_fd = p->from_sender.write_fd;
  p->receiver = spawn(p->all_but({control_fd, records_fd}),
                      [&] { return run_receiver(spec, progress, control_fd, records_fd); });
  p->sender = spawn(p->all_but({report_fd}), [&] { return run_sender(spec, progress, report_fd); });
  close_fd(&p->control.read_fd);
  close_fd(&p->from_receiver.write_fd);
  close_fd(&p->from_sender.write_fd);
}

/// Collects both reports; an error message, or empty when both arrived intact.
std::string collect(const CaseSpec& spec, CaseProcesses* p, SenderReport* sender,
                    ReceiverHeader* header, std::vector<ReceiveRecord>* records) {
  std::vector<char> sender_bytes;
  std::vector<char> receiver_bytes;
  const bool sender_done = read_to_eof(
      p->from_sender.read_fd, spec.warmup_s + spec.duration_s + kSenderSlackS, &sender_bytes);
  close_fd(&p->control.write_fd);  // tells the receiver to stop and report
  const bool receiver_done =
      read_to_eof(p->from_receiver.read_fd, kReceiverTimeoutS, &receiver_bytes);
  reap(p->sender, !sender_done);
  reap(p->receiver, !receiver_done);
  close_fd(&p->from_sender.read_fd);
  close_fd(&p->from_receiver.read_fd);
  if (!sender_done || !parse_sender(sender_bytes, sender)) return "sender timed out or crashed";
  if (!receiver_done || !parse_receiver(receiver_bytes, header, records)) {
    return "receiver timed out or crashed";
  }
  if (sender->status != kRoleOk) return std::string("sender: ") + describe_status(sender->status);
  if (header->status != kRoleOk) return std::string("receiver: ") + describe_status(header->status);
  return {};
}

}  // namespace

CaseResult run_case(const CaseSpec& spec) {
  SharedBlock shared;
  CaseProcesses processes;
  const double loopback_before_mb = loopback_tx_mb();
  start_children(spec, shared.get(), &processes);
  SenderReport sender;
  ReceiverHeader header;
  std::vector<ReceiveRecord> records;
  const std::string error = collect(spec, &processes, &sender, &header, &records);
  CaseResult result = summarize(spec, sender, records);
  result.error = error;
  result.loopback_mb = loopback_tx_mb() - loopback_before_mb;
  return result;
}

int thread_count() {
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return -1;
  int count = 0;
  while (const dirent* entry = readdir(dir)) {
    if (entry->d_name[0] != '.') ++count;
  }
  closedir(dir);
  return count;
}

}  // namespace endoscan::bench
