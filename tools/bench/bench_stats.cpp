#include "bench_stats.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace endoscan::bench {
namespace {

constexpr double kNsPerUs = 1e3;
constexpr double kNsPerS = 1e9;
constexpr double kBytesPerMb = 1e6;

// Every figure a median is taken of.
constexpr double CaseResult::*kFigures[] = {
    &CaseResult::sent,           &CaseResult::received,      &CaseResult::loss_pct,
    &CaseResult::p50_us,         &CaseResult::p99_us,        &CaseResult::mean_us,
    &CaseResult::max_us,         &CaseResult::msgs_per_s,    &CaseResult::mb_per_s,
    &CaseResult::write_failures, &CaseResult::window_stalls, &CaseResult::bad_size,
    &CaseResult::loopback_mb};

/// Nearest-rank percentile of sorted values, `fraction` in (0, 1].
double percentile(const std::vector<double>& sorted, double fraction) {
  if (sorted.empty()) return 0.0;
  const auto rank =
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t middle = values.size() / 2;
  return values.size() % 2 == 1 ? values[middle] : (values[middle - 1] + values[middle]) / 2.0;
}

/// The measured records, each sequence number once.
std::vector<ReceiveRecord> measured_records(const SenderReport& sender,
                                            const std::vector<ReceiveRecord>& records) {
  const std::int64_t first = sender.first_measured_seq;
  const std::int64_t count = std::max<std::int64_t>(sender.sent_total - first, 0);
  std::vector<bool> seen(static_cast<std::size_t>(count), false);
  std::vector<ReceiveRecord> measured;
  for (const ReceiveRecord& record : records) {
    const std::int64_t index = record.seq - first;
    if (index < 0 || index >= count || seen[static_cast<std::size_t>(index)]) continue;
    seen[static_cast<std::size_t>(index)] = true;
    measured.push_back(record);
  }
  return measured;
}

void add_latency(const std::vector<ReceiveRecord>& measured, CaseResult* result) {
  std::vector<double> latency_us;
  latency_us.reserve(measured.size());
  for (const auto& record : measured) latency_us.push_back(static_cast<double>(record.latency_ns) / kNsPerUs);
  std::sort(latency_us.begin(), latency_us.end());
  result->p50_us = percentile(latency_us, 0.50);
  result->p99_us = percentile(latency_us, 0.99);
  result->max_us = latency_us.empty() ? 0.0 : latency_us.back();
  const double sum_us = std::accumulate(latency_us.begin(), latency_us.end(), 0.0);
  result->mean_us = latency_us.empty() ? 0.0 : sum_us / static_cast<double>(latency_us.size());
}

void add_throughput(const SenderReport& sender, const std::vector<ReceiveRecord>& measured,
                    CaseResult* result) {
  std::int64_t last_receive_ns = sender.measured_start_ns;
  double data_bytes = 0.0;
  for (const auto& record : measured) {
    last_receive_ns = std::max(last_receive_ns, record.receive_ns);
    data_bytes += static_cast<double>(record.data_bytes);
  }
  const double window_s = static_cast<double>(last_receive_ns - sender.measured_start_ns) / kNsPerS;
  if (window_s <= 0.0) return;
  result->msgs_per_s = result->received / window_s;
  result->mb_per_s = data_bytes / kBytesPerMb / window_s;
}

}  // namespace

CaseResult summarize(const CaseSpec& spec, const SenderReport& sender,
                     const std::vector<ReceiveRecord>& records) {
  CaseResult result;
  result.spec = spec;
  const std::vector<ReceiveRecord> measured = measured_records(sender, records);
  result.sent =
      static_cast<double>(std::max<std::int64_t>(sender.sent_total - sender.first_measured_seq, 0));
  result.received = static_cast<double>(measured.size());
  result.loss_pct =
      result.sent > 0.0 ? 100.0 * (result.sent - result.received) / result.sent : 100.0;
  result.write_failures = static_cast<double>(sender.write_failures);
  result.window_stalls = static_cast<double>(sender.window_stalls);
  const auto expected_bytes = static_cast<std::int64_t>(spec.image.data_bytes());
  result.bad_size =
      static_cast<double>(std::count_if(measured.begin(), measured.end(), [&](const auto& r) {
        return r.data_bytes != expected_bytes;
      }));
  add_latency(measured, &result);
  add_throughput(sender, measured, &result);
  return result;
}

CaseResult median_of(const std::vector<CaseResult>& runs) {
  CaseResult result = runs.front();
  for (const auto figure : kFigures) {
    std::vector<double> values;
    values.reserve(runs.size());
    for (const auto& run : runs) values.push_back(run.*figure);
    result.*figure = median(values);
  }
  result.error.clear();
  for (const auto& run : runs) {
    if (!run.error.empty() && result.error.empty()) result.error = run.error;
  }
  return result;
}

bool delivered(const CaseResult& result) {
  return result.error.empty() && result.received > 0.0 && result.loss_pct < 100.0;
}

}  // namespace endoscan::bench
