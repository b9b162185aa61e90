#pragma once
/// @file bench_process.hpp
/// Runs one case as two forked processes and gathers what they report.

#include "bench_types.hpp"

namespace endoscan::bench {

/// Forks a receiver and a sender (each with its own Context), waits for both and returns
/// the case's figures. Must be called from a process that has no DDS participant and no
/// other thread, so that forking is safe.
CaseResult run_case(const CaseSpec& spec);

/// Threads of this process (from /proc/self/task).
int thread_count();

}  // namespace endoscan::bench
