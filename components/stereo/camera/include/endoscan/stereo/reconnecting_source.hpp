#pragma once
/// @file reconnecting_source.hpp
/// A stereo source that survives an unplugged cable: it keeps trying to open its device.

#include "endoscan/stereo/stereo_source.hpp"

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

namespace endoscan::stereo {

/// How often to retry and where to say so.
struct ReconnectOptions {
  /// Seconds between attempts to open a missing or lost source.
  double retry_period_s = 1.0;
  /// One line per failed attempt or lost source; empty = silent.
  std::function<void(const std::string&)> log_warning;
  /// One line when the source opens (again); empty = silent.
  std::function<void(const std::string&)> log_info;
};

/// Wraps a source so that a camera missing at start-up or lost later (cable pulled, device
/// reset) is retried every `retry_period_s` instead of ending the stream: grab() waits until
/// the next attempt is due, tries to open, and returns the error (with what to check) if the
/// source is still down. Each failed attempt is logged once. A finished() source (end of a
/// recording) is not reopened. interrupt() wakes a waiting grab() so a capture thread can
/// stop promptly; grab() then returns an error until the object is destroyed.
class ReconnectingSource : public StereoSource {
 public:
  ReconnectingSource(std::unique_ptr<StereoSource> inner, ReconnectOptions options);

  core::Status open() override;
  core::Status grab(StereoPair* pair) override;
  void close() override { inner_->close(); }
  bool is_open() const override { return inner_->is_open(); }
  bool finished() const override { return inner_->finished(); }
  std::string describe() const override { return inner_->describe(); }

  void interrupt();
  /// Attempts to open made so far (the first one included).
  int open_attempts() const { return open_attempts_; }

 private:
  bool wait_for_next_attempt();
  void schedule_retry(const std::string& reason);

  std::unique_ptr<StereoSource> inner_;
  ReconnectOptions options_;
  std::chrono::steady_clock::time_point next_attempt_{};
  int open_attempts_ = 0;
  bool was_open_ = false;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool interrupted_ = false;
};

}  // namespace endoscan::stereo
