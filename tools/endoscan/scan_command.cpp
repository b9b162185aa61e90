// `endoscan scan`: sends a ScanRequest to the scan executive, follows /scan/status with a
// progress bar until the region is done or stopped, and optionally writes its trajectories
// and an accuracy summary.
#include "commands.hpp"
#include "scan_report.hpp"
#include "scan_session.hpp"

#include <cstdio>
#include <ctime>
#include <memory>

namespace endoscan::cli {
namespace {

int run_scan(ScanArgs args) {
  if (args.region_id.empty()) {
    args.region_id = "r" + std::to_string(std::time(nullptr) % 1000000);
  }
  args.record = !args.out_dir.empty();
  ScanSession session(args);
  core::Status s = session.open();
  if (s) s = session.send_request();
  if (!s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  std::fprintf(stderr, "scan of region %s requested (%s)\n", args.region_id.c_str(), args.pattern.c_str());
  const int rc = session.follow();
  if (args.out_dir.empty()) return rc;
  const ScanRecord record = session.record();
  if (core::Status w = write_scan_report(record, args.out_dir); !w) {
    std::fprintf(stderr, "error: %s\n", w.message().c_str());
    return 2;
  }
  const ScanAccuracy a = compute_scan_accuracy(record);
  std::printf("region %s: %s, coverage %.1f %%, %.0f s; true tip vs desired (local, %d samples): in-plane %.3f +- %.3f mm "
              "(max %.3f), rotation %.2f +- %.2f deg, along the axis %.3f mm; filter error %.3f mm\n",
              record.region_id.c_str(), record.final_state.c_str(), 100.0 * record.coverage_fraction, record.duration_s,
              a.samples, a.in_plane_mm_mean, a.in_plane_mm_std, a.in_plane_mm_max, a.rot_deg_mean, a.rot_deg_std,
              a.normal_mm_mean, a.filter_mm_mean);
  return rc;
}

}  // namespace

void add_scan_command(CLI::App& app, Action* action) {
  auto args = std::make_shared<ScanArgs>();
  CLI::App* cmd = app.add_subcommand("scan", "Scan a tissue region: send a request to the scan executive and follow it");
  auto* px = cmd->add_option("--target-px", args->target_px, "Target pixel U,V on the left image")->delimiter(',')->expected(2);
  auto* m = cmd->add_option("--target-m", args->target_m, "Target point X,Y,Z in the camera frame, m")->delimiter(',')->expected(3);
  px->excludes(m);
  cmd->add_option("--pattern", args->pattern, "spiral or raster")->check(CLI::IsMember({"spiral", "raster"}));
  cmd->add_option("--width-mm", args->width_mm, "Scan width, mm (0: the planner's default)")->check(CLI::Range(0.0, 5.0));
  cmd->add_option("--speed-mm-s", args->speed_mm_s, "Local scan speed, mm/s (0: the executive's default)")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--region", args->region_id, "Region id (default r<time>); its mosaic is mosaic_<id>");
  cmd->add_option("--out", args->out_dir, "Write trajectories (CSV, PNG) and an accuracy summary here");
  cmd->add_option("--timeout-s", args->timeout_s, "Give up on the scan after this long, s")->check(CLI::Range(1.0, 7200.0));
  cmd->add_option("--ready-timeout-s", args->ready_timeout_s, "Wait this long for the executive to be ready, s")
      ->check(CLI::Range(1.0, 3600.0));
  cmd->callback([args, action, px, m] {
    if (px->count() == 0 && m->count() == 0) throw CLI::ValidationError("--target-px or --target-m is required");
    *action = [args] { return run_scan(*args); };
  });
}

}  // namespace endoscan::cli
