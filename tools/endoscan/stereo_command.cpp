// `endoscan stereo`: disparity (and optionally the surface) of a user's own image pair.
#include "commands.hpp"

#include "endoscan/stereo/ply_writer.hpp"
#include "endoscan/stereo/rectification_check.hpp"
#include "endoscan/stereo/stereo_reconstructor.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <memory>

namespace endoscan::cli {
namespace {

struct StereoOptions {
  std::string left, right, calib;
  std::string method = "elas";
  std::string preset = "robotics";
  int disp_min = 0;
  int disp_max = 255;
  int threads = 2;
  std::string out_disparity, out_cloud;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

core::Status read_image(const std::string& path, cv::Mat* image) {
  *image = cv::imread(path, cv::IMREAD_COLOR);
  if (image->empty()) return core::Status::error("cannot read '" + path + "' (missing, empty or not an image)");
  return core::Status::ok();
}

bool has_tiff_extension(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  return ext == ".tif" || ext == ".tiff" || ext == ".TIF" || ext == ".TIFF";
}

stereo::ReconstructionOptions reconstruction_options(const StereoOptions& o) {
  stereo::ReconstructionOptions r;
  (void)stereo::parse_matcher_method(o.method, &r.matcher.method);  // CLI11 admits only elas, sgbm
  r.matcher.preset = o.preset;
  r.matcher.disp_min = o.disp_min;
  r.matcher.disp_max = o.disp_max;
  r.matcher.threads = o.threads;
  return r;
}

/// Without a calibration: the pair must already be rectified; no cloud (no focal length).
core::Status match_rectified(const StereoOptions& o, const cv::Mat& left, const cv::Mat& right,
                             stereo::Reconstruction* out) {
  if (!o.out_cloud.empty()) return core::Status::error("--out-cloud needs --calib (the focal length and baseline)");
  if (core::Status s = stereo::check_rectified(left, right); !s) return s;
  std::unique_ptr<stereo::DisparityMatcher> matcher;
  if (core::Status s = stereo::make_matcher(reconstruction_options(o).matcher, &matcher); !s) return s;
  return matcher->compute(left, right, out->disparity_px);
}

core::Status reconstruct_calibrated(const StereoOptions& o, const cv::Mat& left, const cv::Mat& right,
                                    stereo::Reconstruction* out) {
  stereo::StereoCalibration calibration;
  if (core::Status s = stereo::read_stereo_calibration(o.calib, &calibration); !s) return s;
  stereo::StereoReconstructor reconstructor;
  if (core::Status s = reconstructor.init(calibration, reconstruction_options(o)); !s) return s;
  return reconstructor.reconstruct(left, right, !o.out_cloud.empty(), out);
}

int run_stereo(const StereoOptions& o) {
  if (!has_tiff_extension(o.out_disparity)) return fail("--out-disparity must end in .tif or .tiff (32-bit float TIFF)");
  cv::Mat left, right;
  if (core::Status s = read_image(o.left, &left); !s) return fail(s.message());
  if (core::Status s = read_image(o.right, &right); !s) return fail(s.message());
  if (left.size() != right.size()) {
    return fail("the images differ in size: " + o.left + " is " + std::to_string(left.cols) + "x" +
                std::to_string(left.rows) + ", " + o.right + " is " + std::to_string(right.cols) + "x" +
                std::to_string(right.rows));
  }
  if (o.disp_max >= left.cols) return fail("--disp-max " + std::to_string(o.disp_max) + " is not smaller than the image width " + std::to_string(left.cols));
  stereo::Reconstruction result;
  const core::Status done = o.calib.empty() ? match_rectified(o, left, right, &result)
                                            : reconstruct_calibrated(o, left, right, &result);
  if (!done) return fail(done.message());
  if (!cv::imwrite(o.out_disparity, result.disparity_px)) return fail("cannot write '" + o.out_disparity + "'");
  const double density = cv::countNonZero(result.disparity_px > 0.0F) / static_cast<double>(result.disparity_px.total());
  std::printf("%s: %dx%d, %.1f%% of pixels with a disparity\n", o.out_disparity.c_str(), result.disparity_px.cols,
              result.disparity_px.rows, 100.0 * density);
  if (!o.calib.empty()) {
    std::printf("rectify %.1f ms, match %.1f ms, surface %.1f ms\n", result.rectify_ms, result.match_ms, result.surface_ms);
  }
  if (o.out_cloud.empty()) return 0;
  if (core::Status s = stereo::write_ply(o.out_cloud, result.cloud); !s) return fail(s.message());
  std::printf("%s: %zu points with normals\n", o.out_cloud.c_str(), result.cloud.points.size());
  return 0;
}

}  // namespace

void add_stereo_command(CLI::App& app, Action* action) {
  auto options = std::make_shared<StereoOptions>();
  CLI::App* cmd = app.add_subcommand("stereo", "Disparity map (and surface) of a stereo image pair");
  cmd->add_option("--left", options->left, "Left image")->required();
  cmd->add_option("--right", options->right, "Right image")->required();
  cmd->add_option("--calib", options->calib,
                  "Stereo calibration YAML (endoscan calibrate stereo); without it the pair must be rectified");
  cmd->add_option("--method", options->method, "elas or sgbm")->check(CLI::IsMember({"elas", "sgbm"}));
  cmd->add_option("--preset", options->preset, "ELAS parameter set")->check(CLI::IsMember({"robotics", "middlebury"}));
  cmd->add_option("--disp-min", options->disp_min, "Smallest disparity searched, px")->check(CLI::NonNegativeNumber);
  cmd->add_option("--disp-max", options->disp_max, "Largest disparity searched, px")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", options->threads, "Worker threads")->check(CLI::Range(1, 64));
  cmd->add_option("--out-disparity", options->out_disparity, "Disparity, 32-bit float TIFF in px, 0 = invalid")->required();
  cmd->add_option("--out-cloud", options->out_cloud, "Surface with normals as PLY (needs --calib)");
  cmd->callback([options, action] { *action = [options] { return run_stereo(*options); }; });
}

}  // namespace endoscan::cli
