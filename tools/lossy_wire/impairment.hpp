#pragma once
/// @file impairment.hpp
/// The loss and delay that lossy_wire applies to each Ethernet frame, apart from the sockets,
/// so that tests can check the figures without a network.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <utility>
#include <vector>

namespace endoscan::lossy_wire {

using Clock = std::chrono::steady_clock;

/// What one direction of the wire does to the frames it carries: drops each with probability
/// `loss_fraction` (independently, from a seeded generator, so that a run can be repeated) and
/// holds the others for `delay`, in order. This is what `tc netem loss P% delay D` does per
/// packet on a kernel that has netem; frames are kept whole (with their offload header), so an
/// IP datagram split into N fragments is lost with probability 1 - (1 - P)^N, as on a real LAN.
class Impairment {
 public:
  struct Frame {
    Clock::time_point due;
    std::vector<std::uint8_t> bytes;
  };

  Impairment(double loss_fraction, std::chrono::nanoseconds delay, std::uint64_t seed)
      : loss_fraction_(loss_fraction), delay_(delay), random_(seed) {}

  /// Takes a frame that arrived at `now`: dropped (false) or queued until now + delay (true).
  bool offer(std::vector<std::uint8_t> bytes, Clock::time_point now) {
    ++offered_;
    if (loss_fraction_ > 0.0 && uniform_(random_) < loss_fraction_) {
      ++dropped_;
      return false;
    }
    queue_.push_back({now + delay_, std::move(bytes)});
    return true;
  }

  /// The oldest queued frame if it is due at `now` (removed from the queue), else nothing.
  std::optional<Frame> pop_due(Clock::time_point now) {
    if (queue_.empty() || queue_.front().due > now) return std::nullopt;
    Frame frame = std::move(queue_.front());
    queue_.pop_front();
    return frame;
  }

  /// When the next queued frame is due; nothing while the queue is empty.
  std::optional<Clock::time_point> next_due() const {
    if (queue_.empty()) return std::nullopt;
    return queue_.front().due;
  }

  std::uint64_t offered() const { return offered_; }
  std::uint64_t dropped() const { return dropped_; }
  std::size_t queued() const { return queue_.size(); }

 private:
  double loss_fraction_;
  std::chrono::nanoseconds delay_;
  std::mt19937_64 random_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::deque<Frame> queue_;
  std::uint64_t offered_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace endoscan::lossy_wire
