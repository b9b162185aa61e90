// The two-machine deployment on a virtual LAN: the host PC's launch (bringup/host_pc.sh) in one
// network namespace, the mosaic PC's (bringup/mosaic_pc.sh) in another, UDP only, joined by one
// Ethernet link. A short spiral scan completes over a clean link and again with 2 % loss and 2 ms
// delay each way; each time the mosaic is built on the mosaic PC and its shifts reach the host
// PC's pose filter. Prints, per link, the pCLE frames lost between pcle_bridge and the mosaicker
// and the delay of /mosaic/shift across the link (DDS reception minus source time: the two
// namespaces share one clock). Needs root; skipped otherwise.
#include "child_process.hpp"
#include "launch_file.hpp"
#include "virtual_lan.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace {

using endoscan::test::ChildProcess;
using endoscan::test::VirtualLan;
using SteadyClock = std::chrono::steady_clock;

// Below the ctest TIMEOUT (330 s), which would SIGKILL the test and leave the namespaces behind.
constexpr double kTestBoundS = 300.0;
constexpr double kScanTimeoutS = 110.0;
constexpr double kLossFraction = 0.02;
constexpr double kDelayMs = 2.0;
// An ordinary Ethernet LAN: a 90 KB pCLE frame crosses it as 62 IP fragments. Jumbo frames
// for comparison: ENDOSCAN_VIRTUAL_LAN_MTU=9000.
int mtu_bytes() {
  const char* text = std::getenv("ENDOSCAN_VIRTUAL_LAN_MTU");
  return text != nullptr && *text != '\0' ? std::atoi(text) : 1500;
}
// Shifts of the last frames may still be on their way when the probe stops.
constexpr std::int64_t kInFlightNs = 1'000'000'000;

/// What one scan over the link showed.
struct LinkFigures {
  std::size_t frames_published = 0;  ///< pCLE frames pcle_bridge published on the host PC
  std::size_t frames_mosaicked = 0;  ///< ... of which the mosaicker on the mosaic PC processed
  std::size_t shifts_lost = 0;       ///< ... whose /mosaic/shift never reached the host PC
  std::size_t shifts = 0;            ///< /mosaic/shift received on the host PC
  double shift_delay_p50_ms = 0.0;
  double shift_delay_p99_ms = 0.0;
  double shift_delay_max_ms = 0.0;
  std::uint64_t mosaic_frames = 0;   ///< the region's frame_count in /mosaic/info
  std::uint64_t filter_pcle = 0;     ///< pCLE shifts pose_filter accepted while the scan ran
  std::uint64_t filter_too_old = 0;  ///< measurements pose_filter rejected as too old meanwhile
  std::size_t frames_dropped() const { return frames_published - frames_mosaicked; }
};

double quantile_ms(std::vector<std::int64_t> values_ns, double q) {
  if (values_ns.empty()) return 0.0;
  std::sort(values_ns.begin(), values_ns.end());
  const auto index = static_cast<std::size_t>(std::lround(q * static_cast<double>(values_ns.size() - 1)));
  return 1e-6 * static_cast<double>(values_ns[index]);
}

/// The window counted: frames from the first shift the probe had (its subscription matched)
/// to a second before its last frame (later shifts may still be on their way).
struct Window {
  std::int64_t first_ns = 0;
  std::int64_t last_ns = -1;
  bool contains(std::int64_t stamp_ns) const { return stamp_ns >= first_ns && stamp_ns <= last_ns; }
};

/// Frames the mosaicker processed in the window: it numbers them within each region, lost
/// shifts included, so the span of the numbers that came back counts them.
std::size_t frames_mosaicked(const nlohmann::json& probe, const Window& window, std::size_t* shifts_in_window) {
  const auto stamps = probe.at("shift_stamps_ns").get<std::vector<std::int64_t>>();
  const auto sequences = probe.at("shift_sequences").get<std::vector<std::uint64_t>>();
  const auto regions = probe.at("shift_regions").get<std::vector<std::string>>();
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> spans;
  std::set<std::int64_t> counted;
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    if (!window.contains(stamps[i]) || !counted.insert(stamps[i]).second) continue;
    auto [it, added] = spans.try_emplace(regions[i], sequences[i], sequences[i]);
    it->second = {std::min(it->second.first, sequences[i]), std::max(it->second.second, sequences[i])};
  }
  *shifts_in_window = counted.size();
  std::size_t frames = 0;
  for (const auto& [region, span] : spans) frames += span.second - span.first + 1;
  return frames;
}

void count_frames(const nlohmann::json& probe, LinkFigures* figures) {
  const auto pcle = probe.at("pcle_stamps_ns").get<std::vector<std::int64_t>>();
  const auto stamps = probe.at("shift_stamps_ns").get<std::vector<std::int64_t>>();
  if (pcle.empty() || stamps.empty()) return;
  const Window window{*std::min_element(stamps.begin(), stamps.end()),
                      *std::max_element(pcle.begin(), pcle.end()) - kInFlightNs};
  const std::set<std::int64_t> published(pcle.begin(), pcle.end());
  figures->frames_published = static_cast<std::size_t>(
      std::count_if(published.begin(), published.end(), [&](std::int64_t s) { return window.contains(s); }));
  std::size_t shifts_in_window = 0;
  figures->frames_mosaicked = std::min(frames_mosaicked(probe, window, &shifts_in_window), figures->frames_published);
  figures->shifts_lost = figures->frames_mosaicked - std::min(shifts_in_window, figures->frames_mosaicked);
}

LinkFigures analyse(const nlohmann::json& probe, const std::string& region) {
  LinkFigures figures;
  count_frames(probe, &figures);
  const auto delays = probe.at("shift_delays_ns").get<std::vector<std::int64_t>>();
  figures.shifts = delays.size();
  figures.shift_delay_p50_ms = quantile_ms(delays, 0.50);
  figures.shift_delay_p99_ms = quantile_ms(delays, 0.99);
  figures.shift_delay_max_ms = quantile_ms(delays, 1.0);
  figures.mosaic_frames = probe.at("mosaic_frames").value(region, std::uint64_t{0});
  return figures;
}

/// The sum of one number in pose_filter's summary lines (`pattern` captures it) in this log.
std::uint64_t sum_in_filter_summaries(const std::string& log, const std::regex& pattern) {
  std::uint64_t total = 0;
  for (std::sregex_iterator it(log.begin(), log.end(), pattern), end; it != end; ++it) {
    total += std::stoull((*it)[1].str());
  }
  return total;
}

void read_filter_summaries(const std::string& log, LinkFigures* figures) {
  static const std::regex accepted(R"(\[pose_filter\][^\n]*accepted [0-9]+ camera \+ ([0-9]+) pCLE)");
  static const std::regex too_old(R"(\[pose_filter\][^\n]*rejected ([0-9]+) too old)");
  figures->filter_pcle = sum_in_filter_summaries(log, accepted);
  figures->filter_too_old = sum_in_filter_summaries(log, too_old);
}

/// The two PCs' launches, the probe and the scans, in their namespaces.
class TwoMachines {
 public:
  TwoMachines(VirtualLan& lan, const std::string& work_dir)
      : lan_(lan), work_dir_(work_dir), domain_(endoscan::test::random_domain_id()) {}

  void start() {
    const std::string bringup = std::string(ENDOSCAN_SOURCE_DIR) + "/bringup/";
    const std::string host_file = endoscan::test::write_launch_file(bringup + "host_pc.yaml", work_dir_ + "/host.yaml", {});
    const std::string mosaic_file = endoscan::test::write_launch_file(
        bringup + "mosaic_pc.yaml", work_dir_ + "/mosaic.yaml",
        {{"mosaicker", {{"save_dir", mosaics_dir()}}}, {"fusion3d", {{"export_dir", work_dir_ + "/fusion"}}}});
    mosaic_ = start_launch(lan_.mosaic_namespace(), bringup + "mosaic_pc.sh", mosaic_file, VirtualLan::kMosaicAddress);
    host_ = start_launch(lan_.host_namespace(), bringup + "host_pc.sh", host_file, VirtualLan::kHostAddress);
  }

  /// One scan of `region` with the probe watching on the host PC; the scan's exit code.
  int scan(const std::string& region, LinkFigures* figures, std::string* output, double* duration_s) {
    const std::string probe_file = work_dir_ + "/probe_" + region + ".json";
    ChildProcess probe(lan_.in_namespace(lan_.host_namespace(), {LINK_PROBE_EXE, probe_file}), host_environment());
    EXPECT_TRUE(endoscan::test::wait_until([&] { return probe.output().find("ready") != std::string::npos; }, 60.0))
        << "no /pcle/image and /mosaic/shift on the host PC: " << probe.output() << host_log() << mosaic_log();
    const std::size_t log_start = host_log().size();
    const auto start = SteadyClock::now();
    const int code = run_scan(region, output);
    *duration_s = std::chrono::duration<double>(SteadyClock::now() - start).count();
    const std::string log = host_log();
    probe.signal(SIGINT);
    EXPECT_EQ(probe.wait(10.0), 0) << probe.output();
    std::ifstream in(probe_file);
    *figures = analyse(nlohmann::json::parse(in), region);
    read_filter_summaries(log.substr(std::min(log_start, log.size())), figures);
    return code;
  }

  /// Stops the mosaic PC (its mosaicker saves the open region) and then the host PC.
  void stop() {
    if (mosaic_) {
      EXPECT_EQ(stop_launch(mosaic_.get()), 0) << mosaic_log();
    }
    if (host_) {
      EXPECT_EQ(stop_launch(host_.get()), 0) << host_log();
    }
  }

  std::string mosaics_dir() const { return work_dir_ + "/mosaics"; }
  std::string host_log() const { return host_ ? host_->output() : ""; }
  std::string mosaic_log() const { return mosaic_ ? mosaic_->output() : ""; }

 private:
  std::map<std::string, std::string> environment(const char* address) const {
    // The machine's own ROS settings must not keep the traffic on loopback.
    return {{"ROS_DOMAIN_ID", std::to_string(domain_)}, {"ENDOSCAN_TRANSPORT", "udp"},
            {"ENDOSCAN_INTERFACES", address},           {"ROS_LOCALHOST_ONLY", ""},
            {"ROS_AUTOMATIC_DISCOVERY_RANGE", ""},      {"ROS_STATIC_PEERS", ""},
            {"ENDOSCAN_EXE", ENDOSCAN_EXE}};
  }
  std::map<std::string, std::string> host_environment() const { return environment(VirtualLan::kHostAddress); }

  std::unique_ptr<ChildProcess> start_launch(const std::string& name, const std::string& script,
                                             const std::string& file, const char* address) {
    return std::make_unique<ChildProcess>(
        lan_.in_namespace(name, {script, "--launch", file, "--domain", std::to_string(domain_), "--interface", address}),
        environment(address));
  }

  int run_scan(const std::string& region, std::string* output) {
    ChildProcess run(lan_.in_namespace(lan_.host_namespace(),
                                       {ENDOSCAN_EXE, "scan", "--target-px", "330,230", "--pattern", "spiral",
                                        "--width-mm", "1.0", "--region", region, "--ready-timeout-s", "60",
                                        "--timeout-s", std::to_string(kScanTimeoutS)}),
                     host_environment());
    const int code = run.wait(kScanTimeoutS + 70.0);
    *output = run.output();
    return code;
  }

  static int stop_launch(ChildProcess* launch) {
    launch->signal(SIGINT);
    const int code = launch->wait(25.0);
    return code >= 0 ? code : launch->stop(2.0);
  }

  VirtualLan& lan_;
  std::string work_dir_;
  int domain_;
  std::unique_ptr<ChildProcess> host_;
  std::unique_ptr<ChildProcess> mosaic_;
};

void print_figures(const std::string& link, const std::string& region, int code, double duration_s,
                   const LinkFigures& f) {
  const double dropped_pct = f.frames_published > 0 ? 100.0 * static_cast<double>(f.frames_dropped()) /
                                                           static_cast<double>(f.frames_published)
                                                     : 0.0;
  const std::string end = code == 0 ? "DONE" : "not done (exit " + std::to_string(code) + ")";
  std::printf("[virtual_lan] %s: scan %s %s in %.1f s; mosaic %llu frames on the mosaic PC; pose_filter accepted %llu "
              "pCLE shifts (rejected %llu measurements as too old)\n",
              link.c_str(), region.c_str(), end.c_str(), duration_s, static_cast<unsigned long long>(f.mosaic_frames),
              static_cast<unsigned long long>(f.filter_pcle), static_cast<unsigned long long>(f.filter_too_old));
  std::printf("[virtual_lan] %s: dropped pCLE frames %zu of %zu (%.2f %%); shifts lost on the way back %zu\n",
              link.c_str(), f.frames_dropped(), f.frames_published, dropped_pct, f.shifts_lost);
  std::printf("[virtual_lan] %s: /mosaic/shift delay across the link p99 %.2f ms (p50 %.2f ms, max %.2f ms, %zu shifts)\n",
              link.c_str(), f.shift_delay_p99_ms, f.shift_delay_p50_ms, f.shift_delay_max_ms, f.shifts);
  std::fflush(stdout);
}

void expect_scan_over_the_link(const std::string& region, int code, const std::string& output, const LinkFigures& f) {
  EXPECT_EQ(code, 0) << "the scan of " << region << " did not end DONE: " << output;
  EXPECT_GT(f.mosaic_frames, 100U) << "no mosaic of " << region << " on the mosaic PC";
  EXPECT_GT(f.shifts, 200U) << "few /mosaic/shift reached the host PC";
  EXPECT_GT(f.filter_pcle, 100U) << "the pose filter took in no mosaic shift";
  EXPECT_GT(f.frames_published, 1000U);
}

std::string impaired_link_name(const std::string& method) {
  char name[128];
  std::snprintf(name, sizeof name, "%.0f %% loss + %.0f ms delay each way (%s)", 100.0 * kLossFraction, kDelayMs,
                method.c_str());
  return name;
}

class VirtualLanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string why = VirtualLan::unavailable_reason();
    if (!why.empty()) GTEST_SKIP() << "virtual LAN test skipped: " << why;
    VirtualLan::remove_stale();
    work_dir_ = "/tmp/endoscan_virtual_lan_" + std::to_string(getpid());
    std::filesystem::create_directories(work_dir_);
  }
  void TearDown() override {
    if (!work_dir_.empty()) std::filesystem::remove_all(work_dir_);
  }
  std::string work_dir_;
};

TEST_F(VirtualLanTest, ScanCompletesAcrossACleanAndALossyLink) {
  const auto test_start = SteadyClock::now();
  const int mtu = mtu_bytes();
  VirtualLan lan({mtu, LOSSY_WIRE_EXE});
  const endoscan::test::HardDeadline bound(kTestBoundS, [&lan] { lan.tear_down(); });
  ASSERT_EQ(lan.error(), "");
  TwoMachines machines(lan, work_dir_);
  machines.start();
  const std::vector<std::string> regions = {"lan_clean", "lan_lossy"};
  for (const std::string& region : regions) {
    std::string link = "clean link (kernel bridge)";
    if (region == "lan_lossy") {
      ASSERT_EQ(lan.impair_link(kLossFraction, kDelayMs, 1), "");
      link = impaired_link_name(lan.impairment_method());
    }
    LinkFigures figures;
    std::string output;
    double duration_s = 0.0;
    const int code = machines.scan(region, &figures, &output, &duration_s);
    print_figures(link, region, code, duration_s, figures);
    expect_scan_over_the_link(region, code, output, figures);
  }
  ASSERT_EQ(lan.use_clean_link(), "");
  if (!lan.wire_summary().empty()) std::printf("[virtual_lan] %s\n", lan.wire_summary().c_str());
  machines.stop();
  for (const std::string& region : regions) {
    EXPECT_TRUE(std::filesystem::exists(machines.mosaics_dir() + "/mosaic_" + region + ".png"))
        << "the mosaic PC saved no mosaic of " << region << ": " << machines.mosaic_log();
  }
  std::printf("[virtual_lan] test duration %.0f s (MTU %d bytes)\n",
              std::chrono::duration<double>(SteadyClock::now() - test_start).count(), mtu);
}

}  // namespace
