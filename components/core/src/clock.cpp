#include "endoscan/core/clock.hpp"

#include <chrono>

namespace endoscan::core {

std::int64_t Clock::now_ns() const {
  if (source_ == Source::kSimulation) return sim_time_ns_.load();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace endoscan::core
