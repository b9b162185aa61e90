#include "bench_report.hpp"

#include <cmath>

namespace endoscan::bench {
namespace {

// Column headers carry units; "µs" is two bytes in UTF-8, so headers are padded by hand.
constexpr const char* kHeader =
    "| case | transport | qos         | rate  |   sent |   recv | loss % |   p50 µs |   p99 µs |"
    "  mean µs |    MB/s |   msg/s |  lo MB | note";
constexpr const char* kRule =
    "|------|-----------|-------------|-------|-------:|-------:|-------:|---------:|---------:|"
    "---------:|--------:|--------:|-------:|-----";

std::string count_note(const char* what, double count) {
  if (count <= 0.0) return {};
  return std::string(what) + " " + std::to_string(std::lround(count)) + " ";
}

/// Anything beyond the figures: an error, failed writes, truncated images, window stalls.
std::string note(const CaseResult& result) {
  if (!result.error.empty()) return result.error;
  if (result.received <= 0.0) return "NOTHING RECEIVED";
  return count_note("write failures", result.write_failures) +
         count_note("wrong size", result.bad_size) +
         count_note("window stalls", result.window_stalls);
}

void print_row(std::FILE* out, const CaseResult& r) {
  std::fprintf(out,
               "| %-4s | %-9s | %-11s | %-5s | %6.0f | %6.0f | %6.2f | %8.1f | %8.1f | %8.1f |"
               " %7.2f | %7.0f | %6.0f | %s\n",
               r.spec.image.name.c_str(), core::to_string(r.spec.transport),
               r.spec.qos.name.c_str(), rate_label(r.spec).c_str(), r.sent, r.received, r.loss_pct,
               r.p50_us, r.p99_us, r.mean_us, r.mb_per_s, r.msgs_per_s, r.loopback_mb,
               note(r).c_str());
}

}  // namespace

std::string rate_label(const CaseSpec& spec) {
  if (spec.rate_hz <= 0.0) return "max";
  return std::to_string(std::lround(spec.rate_hz)) + " Hz";
}

void print_table(std::FILE* out, const std::string& title, const std::vector<CaseResult>& rows) {
  std::fprintf(out, "\n### %s\n\n%s\n%s\n", title.c_str(), kHeader, kRule);
  for (const auto& row : rows) print_row(out, row);
  std::fflush(out);
}

void print_progress(std::FILE* out, int index, int total, const CaseSpec& spec) {
  std::fprintf(out, "[%d/%d] %s %s %s %s, %.1f s + %.1f s warm-up\n", index, total,
               spec.image.name.c_str(), core::to_string(spec.transport), spec.qos.name.c_str(),
               rate_label(spec).c_str(), spec.duration_s, spec.warmup_s);
  std::fflush(out);
}

nlohmann::json to_json(const CaseResult& r) {
  return {{"case", r.spec.image.name},
          {"width", r.spec.image.width},
          {"height", r.spec.image.height},
          {"encoding", r.spec.image.encoding},
          {"data_bytes", r.spec.image.data_bytes()},
          {"transport", core::to_string(r.spec.transport)},
          {"qos", r.spec.qos.name},
          {"rate_hz", r.spec.rate_hz},
          {"duration_s", r.spec.duration_s},
          {"warmup_s", r.spec.warmup_s},
          {"window", r.spec.window},
          {"domain_id", r.spec.domain_id},
          {"error", r.error},
          {"sent", r.sent},
          {"received", r.received},
          {"loss_pct", r.loss_pct},
          {"p50_us", r.p50_us},
          {"p99_us", r.p99_us},
          {"mean_us", r.mean_us},
          {"max_us", r.max_us},
          {"msgs_per_s", r.msgs_per_s},
          {"mb_per_s", r.mb_per_s},
          {"write_failures", r.write_failures},
          {"window_stalls", r.window_stalls},
          {"bad_size", r.bad_size},
          {"loopback_mb", r.loopback_mb}};
}

nlohmann::json to_json(const std::vector<CaseResult>& results) {
  nlohmann::json array = nlohmann::json::array();
  for (const auto& result : results) array.push_back(to_json(result));
  return array;
}

}  // namespace endoscan::bench
