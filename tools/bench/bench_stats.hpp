#pragma once
/// @file bench_stats.hpp
/// From raw reports to a case's figures, and medians across repeated runs.

#include <vector>

#include "bench_types.hpp"

namespace endoscan::bench {

/// Figures of the measured part (warm-up dropped): loss by sequence number, latency
/// percentiles (nearest rank), and throughput from the first measured publish to the last
/// measured arrival.
CaseResult summarize(const CaseSpec& spec, const SenderReport& sender,
                     const std::vector<ReceiveRecord>& records);

/// The median of every figure over runs of the same case; the error of the first failed run.
CaseResult median_of(const std::vector<CaseResult>& runs);

/// True when the case delivered something: no error, at least one message, loss below 100 %.
bool delivered(const CaseResult& result);

}  // namespace endoscan::bench
