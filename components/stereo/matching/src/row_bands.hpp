#pragma once
/// @file row_bands.hpp
/// Splitting rows over worker threads (internal to the matching library).

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace endoscan::stereo {

/// Calls fn(begin, end) on contiguous bands of [0, rows) from `threads` threads (the calling
/// thread is one of them). The rows are cut into a few bands per thread, handed out in order
/// as threads come free, so that one thread delayed by another process does not stall the
/// rest. Callers make each row's work depend on its inputs alone, so results do not depend on
/// the thread count or on scheduling.
template <typename Fn>
void for_row_bands(int rows, int threads, const Fn& fn) {
  constexpr int kBandsPerThread = 4;
  const int workers = std::max(1, std::min(threads, rows));
  if (workers == 1) {
    fn(0, rows);
    return;
  }
  const int bands = std::min(rows, workers * kBandsPerThread);
  std::atomic<int> next{0};
  auto work = [&] {
    for (int band = next++; band < bands; band = next++) {
      fn(static_cast<int>(static_cast<long>(rows) * band / bands),
         static_cast<int>(static_cast<long>(rows) * (band + 1) / bands));
    }
  };
  std::vector<std::thread> helpers;
  helpers.reserve(static_cast<std::size_t>(workers - 1));
  for (int i = 0; i < workers - 1; ++i) {
    helpers.emplace_back(work);
  }
  work();
  for (std::thread& helper : helpers) {
    helper.join();
  }
}

/// Runs two independent jobs, concurrently when threads > 1.
template <typename FnA, typename FnB>
void run_pair(int threads, const FnA& first, const FnB& second) {
  if (threads <= 1) {
    first();
    second();
    return;
  }
  std::thread worker(first);
  second();
  worker.join();
}

}  // namespace endoscan::stereo
