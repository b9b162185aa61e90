// `endoscan calibrate probe-rotation`: R_D^I, the pCLE image's rotation about the probe axis,
// from a line scan. It asks the running scan executive for a small raster (its rows are
// straight lines along x_D), records the timed path and /mosaic/shift, fits the rotation that
// maps the mosaic's displacements onto the tip's, and writes it as the mosaicker's
// image_rotation_deg.
#include "commands.hpp"
#include "probe_rotation.hpp"
#include "scan_session.hpp"

#include <cstdio>
#include <ctime>
#include <memory>

namespace endoscan::cli {
namespace {

struct RotationArgs {
  ScanArgs scan;
  std::string out_path = "config/calib/probe_rotation.yaml";
  double interval_s = 0.25;
  double path_delay_s = 0.0;
};

std::vector<StampedShift> stamped_shifts(const ScanRecord& record) {
  std::vector<StampedShift> shifts;
  shifts.reserve(record.shifts.size());
  for (const ShiftSample& s : record.shifts) shifts.push_back({s.stamp_ns, s.dx_um, s.dy_um, s.valid});
  return shifts;
}

void print_fit(const RotationFit& fit) {
  std::printf("R_D^I: image_rotation_deg %.2f (scale %.3f, rms residual %.1f um over %d samples, %.0f um of motion)\n",
              fit.image_rotation_deg, fit.scale, fit.rms_residual_um, fit.samples, fit.motion_um);
  if (fit.mirror_tested) {
    std::printf("mirror check: a flipped image would fit with %.1f um rms (%s)\n", fit.mirror_rms_residual_um,
                fit.mirrored ? "better: the image is mirrored" : "worse: a plain rotation");
  }
}

int run_probe_rotation(RotationArgs args) {
  args.scan.record = true;
  args.scan.pattern = "raster";
  if (args.scan.region_id.empty()) args.scan.region_id = "rotation_" + std::to_string(std::time(nullptr) % 1000000);
  ScanSession session(args.scan);
  core::Status s = session.open();
  if (s) s = session.send_request();
  if (!s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  std::fprintf(stderr, "line scan for R_D^I: region %s (a raster: its rows run along x_D)\n",
               args.scan.region_id.c_str());
  if (session.follow() != 0) {
    std::fprintf(stderr, "error: the line scan did not finish; nothing written\n");
    return 2;
  }
  const ScanRecord record = session.record();
  std::vector<RotationSample> samples;
  RotationFit fit;
  s = rotation_samples(record.local_path, stamped_shifts(record), args.interval_s, args.path_delay_s, &samples);
  if (s) s = fit_image_rotation(samples, &fit);
  if (fit.samples > 0) print_fit(fit);
  if (s) s = write_probe_rotation_yaml(args.out_path, fit);
  if (!s) {
    std::fprintf(stderr, "error: %s\n", s.message().c_str());
    return 2;
  }
  std::printf("wrote %s: give it to the mosaicker as a second params file (bringup/sim_one_box.yaml does)\n",
              args.out_path.c_str());
  return 0;
}

}  // namespace

void add_probe_rotation_subcommand(CLI::App* calibrate, Action* action) {
  auto args = std::make_shared<RotationArgs>();
  CLI::App* cmd = calibrate->add_subcommand(
      "probe-rotation", "R_D^I: the pCLE image's rotation about the probe axis, from a line scan (needs the running "
                        "system: scan executive, planner, servo, mosaicker)");
  auto* px = cmd->add_option("--target-px", args->scan.target_px, "Where to scan: pixel U,V on the left image")
                 ->delimiter(',')
                 ->expected(2);
  auto* m = cmd->add_option("--target-m", args->scan.target_m, "... or a point X,Y,Z in the camera frame, m")
                ->delimiter(',')
                ->expected(3);
  px->excludes(m);
  args->scan.width_mm = 1.0;
  cmd->add_option("--width-mm", args->scan.width_mm, "Length of the lines, mm")->capture_default_str()->check(CLI::Range(0.5, 5.0));
  cmd->add_option("--out", args->out_path, "Write the mosaicker's image_rotation_deg here")->capture_default_str();
  cmd->add_option("--interval-s", args->interval_s, "Length of each compared interval, s")->capture_default_str()
      ->check(CLI::Range(0.05, 5.0));
  cmd->add_option("--timeout-s", args->scan.timeout_s, "Give up on the scan after this long, s")
      ->check(CLI::Range(1.0, 7200.0));
  cmd->callback([args, action, px, m] {
    if (px->count() == 0 && m->count() == 0) throw CLI::ValidationError("--target-px or --target-m is required");
    *action = [args] { return run_probe_rotation(*args); };
  });
}

}  // namespace endoscan::cli
