// endoscan_bench_transport: how fast and how reliably our node layer moves camera images
// between two processes on one machine, over each transport and QoS we deploy.
//
// Why it exists: the pCLE stream (300x300 mono8, 80 Hz) and the laparoscope (720x576 bgr8,
// 25 Hz) cross process boundaries through core::Context/Node, and the choice of transport
// (shared memory vs UDP) and QoS (sensor_data vs reliable) decides their latency and loss.
// Cross-process latency percentiles need two processes sharing CLOCK_MONOTONIC, which a
// micro-benchmark framework does not give, so this tool forks a receiver and a sender per
// case, stamps every image with core::steady_ns(), records publish-to-callback latency in
// the receiver's callback (on its executor thread) and prints one table row per case.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "bench_process.hpp"
#include "bench_report.hpp"
#include "bench_stats.hpp"

namespace {

using namespace endoscan;
using bench::CaseResult;
using bench::CaseSpec;

constexpr double kQuickDurationS = 2.0;
constexpr double kQuickWarmupS = 0.5;
constexpr int kDomainSpan = 200;  // random domains in [1, 200]

struct Options {
  std::vector<std::string> cases = {"pcle", "lap"};
  std::vector<std::string> transports = {"shm+udp", "shm", "udp"};
  std::vector<std::string> qos = {"sensor_data", "reliable"};
  double rate_hz = -1.0;  ///< < 0: each stream's own rate; 0: back to back
  double duration_s = 10.0;
  double warmup_s = 1.0;
  int window = 4;
  int domain_id = -1;
  int repeat = 1;
  std::uint32_t shm_segment_kib = 0;
  bool quick = false;
  std::string json_path;
};

const std::map<std::string, bench::ImageSpec>& image_specs() {
  static const std::map<std::string, bench::ImageSpec> specs = {
      {"pcle", {"pcle", 300, 300, "mono8", 1, 80.0}},
      {"lap", {"lap", 720, 576, "bgr8", 3, 25.0}},
  };
  return specs;
}

bench::QosChoice qos_choice(const std::string& name) {
  if (name == "reliable") return {name, core::QosProfile::default_profile()};
  return {name, core::QosProfile::sensor_data()};
}

void add_case_options(CLI::App& app, Options* o) {
  app.add_option("--cases", o->cases,
                 "Streams: pcle (300x300 mono8 80 Hz), lap (720x576 bgr8 25 Hz)")
      ->delimiter(',')
      ->check(CLI::IsMember({"pcle", "lap"}))
      ->capture_default_str();
  app.add_option("--transports", o->transports, "Transports: shm+udp, shm, udp")
      ->delimiter(',')
      ->check(CLI::IsMember({"shm+udp", "shm", "udp"}))
      ->capture_default_str();
  app.add_option("--qos", o->qos,
                 "QoS: sensor_data (best effort, keep last 5), reliable (default profile)")
      ->delimiter(',')
      ->check(CLI::IsMember({"sensor_data", "reliable"}))
      ->capture_default_str();
  app.add_option("--shm-segment-kib", o->shm_segment_kib,
                 "Shared-memory segment size (default: the Context's, 32 MiB)");
}

void add_timing_options(CLI::App& app, Options* o) {
  app.add_option("--rate-hz", o->rate_hz,
                 "Publish rate for every case; 0 = back to back with --window in flight "
                 "(default: each stream's own rate)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--duration-s", o->duration_s, "Measured seconds per case")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--warmup-s", o->warmup_s, "Warm-up seconds per case, discarded")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--window", o->window, "Back to back: messages in flight at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--quick", o->quick, "Smoke test: 2 s per case, 0.5 s warm-up");
}

void add_run_options(CLI::App& app, Options* o) {
  app.add_option("--domain", o->domain_id, "ROS domain id (default: random from the pid)")
      ->check(CLI::Range(0, 232));
  app.add_option("--repeat", o->repeat, "Run the whole suite this many times; print medians")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--json", o->json_path, "Also write every run and the medians as JSON");
}

CaseSpec make_case(const Options& o, const std::string& image, const std::string& transport,
                   const std::string& qos, int domain_id) {
  CaseSpec spec;
  spec.image = image_specs().at(image);
  (void)core::parse_transport_kind(transport, &spec.transport);  // checked by the CLI
  spec.qos = qos_choice(qos);
  spec.rate_hz = o.rate_hz < 0.0 ? spec.image.rate_hz : o.rate_hz;
  spec.duration_s = o.quick ? kQuickDurationS : o.duration_s;
  spec.warmup_s = o.quick ? kQuickWarmupS : o.warmup_s;
  spec.window = o.window;
  spec.domain_id = domain_id;
  spec.shm_segment_bytes = o.shm_segment_kib * 1024U;
  return spec;
}

/// Every combination, stream-major, so alternatives for one stream run back to back.
std::vector<CaseSpec> build_cases(const Options& o, int domain_id) {
  std::vector<CaseSpec> cases;
  for (const auto& image : o.cases) {
    for (const auto& transport : o.transports) {
      for (const auto& qos : o.qos) cases.push_back(make_case(o, image, transport, qos, domain_id));
    }
  }
  return cases;
}

std::vector<CaseResult> run_suite(const std::vector<CaseSpec>& cases, int run, int runs) {
  std::vector<CaseResult> results;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    std::fprintf(stderr, "run %d/%d ", run, runs);
    bench::print_progress(stderr, static_cast<int>(i) + 1, static_cast<int>(cases.size()),
                          cases[i]);
    results.push_back(bench::run_case(cases[i]));
  }
  return results;
}

std::vector<CaseResult> medians(const std::vector<std::vector<CaseResult>>& runs) {
  std::vector<CaseResult> result;
  for (std::size_t i = 0; i < runs.front().size(); ++i) {
    std::vector<CaseResult> same_case;
    same_case.reserve(runs.size());
    for (const auto& run : runs) same_case.push_back(run[i]);
    result.push_back(bench::median_of(same_case));
  }
  return result;
}

bool write_json(const std::string& path, const std::string& command,
                const std::vector<std::vector<CaseResult>>& runs,
                const std::vector<CaseResult>& median) {
  nlohmann::json doc = {{"command", command}, {"median", bench::to_json(median)}};
  doc["runs"] = nlohmann::json::array();
  for (const auto& run : runs) doc["runs"].push_back(bench::to_json(run));
  std::ofstream file(path);
  file << doc.dump(2) << "\n";
  return static_cast<bool>(file);
}

std::string join_args(int argc, char** argv) {
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i == 0 ? "" : " ") + std::string(argv[i]);
  return command;
}

/// Non-zero when a case of any run delivered nothing (or failed to run at all).
int exit_code(const std::vector<std::vector<CaseResult>>& runs) {
  for (const auto& run : runs) {
    for (const auto& result : run) {
      if (!bench::delivered(result)) return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Publish-to-callback latency and throughput of images between two processes"};
  Options options;
  add_case_options(app, &options);
  add_timing_options(app, &options);
  add_run_options(app, &options);
  CLI11_PARSE(app, argc, argv);
  if (bench::thread_count() != 1) {
    std::fprintf(stderr, "error: the parent must be single-threaded to fork safely\n");
    return 2;
  }
  const int domain_id = options.domain_id >= 0 ? options.domain_id : 1 + getpid() % kDomainSpan;
  std::fprintf(stderr, "ROS domain %d, loopback only\n", domain_id);
  const std::vector<CaseSpec> cases = build_cases(options, domain_id);
  std::vector<std::vector<CaseResult>> runs;
  for (int run = 1; run <= options.repeat; ++run) {
    runs.push_back(run_suite(cases, run, options.repeat));
    if (options.repeat > 1) bench::print_table(stdout, "run " + std::to_string(run), runs.back());
  }
  const std::vector<CaseResult> median = medians(runs);
  bench::print_table(
      stdout,
      options.repeat > 1 ? "median of " + std::to_string(options.repeat) + " runs" : "results",
      median);
  if (!options.json_path.empty() &&
      !write_json(options.json_path, join_args(argc, argv), runs, median)) {
    std::fprintf(stderr, "error: could not write %s\n", options.json_path.c_str());
    return 2;
  }
  return exit_code(runs);
}
