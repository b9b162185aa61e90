#include "endoscan/stereo/reconnecting_source.hpp"

#include <cstdio>
#include <utility>

namespace endoscan::stereo {

using core::Status;

ReconnectingSource::ReconnectingSource(std::unique_ptr<StereoSource> inner,
                                       ReconnectOptions options)
    : inner_(std::move(inner)), options_(std::move(options)) {}

Status ReconnectingSource::open() {
  ++open_attempts_;
  Status status = inner_->open();
  if (!status) {
    schedule_retry(status.message());
    return status;
  }
  if (options_.log_info) {
    options_.log_info((was_open_ ? "reconnected to " : "opened ") + inner_->describe());
  }
  was_open_ = true;
  return status;
}

Status ReconnectingSource::grab(StereoPair* pair) {
  if (inner_->finished()) return Status::error("end of " + inner_->describe());
  if (!inner_->is_open()) {
    if (!wait_for_next_attempt()) return Status::error("interrupted");
    if (Status opened = open(); !opened) return opened;
  }
  Status status = inner_->grab(pair);
  if (!status && !inner_->finished()) {
    inner_->close();
    schedule_retry(status.message());
  }
  return status;
}

void ReconnectingSource::interrupt() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = true;
  }
  wake_.notify_all();
}

bool ReconnectingSource::wait_for_next_attempt() {
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_until(lock, next_attempt_, [this] { return interrupted_; });
  return !interrupted_;
}

void ReconnectingSource::schedule_retry(const std::string& reason) {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(options_.retry_period_s));
  next_attempt_ = std::chrono::steady_clock::now() + period;
  if (!options_.log_warning) return;
  char retry[64];
  std::snprintf(retry, sizeof(retry), "; retrying in %.1f s", options_.retry_period_s);
  // `reason` already says what to check (path, permissions, cable), specific to the cause.
  options_.log_warning(inner_->describe() + " unavailable: " + reason + retry);
}

}  // namespace endoscan::stereo
