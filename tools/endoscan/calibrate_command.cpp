// `endoscan calibrate`: camera and robot calibrations. `calibrate stereo` runs Zhang's method
// on chessboard image pairs and writes the camera_calibration YAML the camera drivers load.
#include "commands.hpp"

#include "endoscan/stereo/stereo_calibrator.hpp"

#include <glob.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace endoscan::cli {
namespace {

struct CalibrateStereoOptions {
  std::string left_pattern;
  std::string right_pattern;
  std::string board = "9x6";
  double square_mm = 0.0;
  double outlier_factor = 2.0;
  bool joint = false;
  std::string out = "config/calib/stereo.yaml";
};

/// The shell's glob, done here so that quoted patterns work the same in any shell; sorted.
bool expand_glob(const std::string& pattern, std::vector<std::string>* files) {
  glob_t matches{};
  const int rc = glob(pattern.c_str(), 0, nullptr, &matches);
  if (rc == 0) {
    for (std::size_t i = 0; i < matches.gl_pathc; ++i) files->emplace_back(matches.gl_pathv[i]);
  }
  globfree(&matches);
  return rc == 0 && !files->empty();
}

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

void print_report(const stereo::StereoCalibrationReport& report,
                  const stereo::StereoCalibration& result) {
  std::printf("%-4s %-32s %-32s %9s %9s  %s\n", "view", "left", "right", "rms_l_px", "rms_r_px",
              "status");
  for (std::size_t i = 0; i < report.views.size(); ++i) {
    const auto& view = report.views[i];
    const char* status = !view.corners_found ? "board not found" : view.outlier ? "OUTLIER (left out)" : "ok";
    std::printf("%-4zu %-32s %-32s %9.3f %9.3f  %s\n", i + 1,
                std::filesystem::path(view.left_file).filename().c_str(),
                std::filesystem::path(view.right_file).filename().c_str(), view.rms_left_px,
                view.rms_right_px, status);
  }
  std::printf("views used %d of %zu; rms left %.3f px, right %.3f px, stereo %.3f px\n",
              report.views_used, report.views.size(), report.rms_left_px, report.rms_right_px,
              report.rms_stereo_px);
  const cv::Vec3d& t = result.T_right_left_m;
  std::printf("fx %.2f / %.2f px, baseline %.4f mm, T_right_left (%.4f, %.4f, %.4f) mm\n",
              result.left.K(0, 0), result.right.K(0, 0), cv::norm(t) * 1e3, t[0] * 1e3,
              t[1] * 1e3, t[2] * 1e3);
}

int calibrate_stereo(const CalibrateStereoOptions& cli) {
  stereo::StereoCalibrationOptions options;
  if (!parse_board(cli.board, &options.board_inner_corners.width, &options.board_inner_corners.height)) {
    return fail("--board '" + cli.board + "': expected inner corners as COLSxROWS, e.g. 9x6");
  }
  if (!expand_glob(cli.left_pattern, &options.left_files)) {
    return fail("--left '" + cli.left_pattern + "': no file matches");
  }
  if (!expand_glob(cli.right_pattern, &options.right_files)) {
    return fail("--right '" + cli.right_pattern + "': no file matches");
  }
  options.square_mm = cli.square_mm;
  options.outlier_factor = cli.outlier_factor;
  options.refine_intrinsics_jointly = cli.joint;
  stereo::StereoCalibration result;
  stereo::StereoCalibrationReport report;
  if (core::Status s = stereo::calibrate_stereo(options, &result, &report); !s) return fail(s.message());
  print_report(report, result);
  if (core::Status s = stereo::write_stereo_calibration(cli.out, result); !s) return fail(s.message());
  std::printf("wrote %s, %s, %s\n", cli.out.c_str(), stereo::left_camera_file(cli.out).c_str(),
              stereo::right_camera_file(cli.out).c_str());
  return 0;
}

void add_stereo_subcommand(CLI::App* calibrate, Action* action) {
  auto options = std::make_shared<CalibrateStereoOptions>();
  CLI::App* cmd = calibrate->add_subcommand(
      "stereo", "Zhang stereo calibration from chessboard pairs -> camera_calibration YAML");
  cmd->add_option("--left", options->left_pattern, "Left images, a quoted glob: 'dir/left*.png'")
      ->required();
  cmd->add_option("--right", options->right_pattern, "Right images, a quoted glob (same order)")
      ->required();
  cmd->add_option("--board", options->board, "Inner corners COLSxROWS")->capture_default_str();
  cmd->add_option("--square-mm", options->square_mm, "Chessboard square side in mm")->required();
  cmd->add_option("--outlier-factor", options->outlier_factor,
                  "Views with RMS above this x the median are left out")
      ->capture_default_str();
  cmd->add_flag("--joint", options->joint,
                "Refine both cameras' intrinsics jointly with the extrinsics (default: fixed)");
  cmd->add_option("--out", options->out, "Stereo YAML; <stem>_left/_right.yaml are written beside")
      ->capture_default_str();
  cmd->callback([options, action] { *action = [options] { return calibrate_stereo(*options); }; });
}

}  // namespace

bool parse_board(const std::string& text, int* cols, int* rows) {
  int c = 0;
  int r = 0;
  char x = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &c, &x, &r, &extra) != 3) return false;
  if ((x != 'x' && x != 'X') || c < 2 || r < 2) return false;
  *cols = c;
  *rows = r;
  return true;
}

void add_calibrate_command(CLI::App& app, Action* action) {
  CLI::App* cmd = app.add_subcommand("calibrate", "Calibrate the cameras, the hand-eye transform and the probe tip");
  cmd->require_subcommand(1);
  add_stereo_subcommand(cmd, action);
  add_calibrate_marker_subcommands(cmd, action);
  add_probe_rotation_subcommand(cmd, action);
}

}  // namespace endoscan::cli
