// `endoscan fuse`: the 3-D fusion offline, from the mosaics a mosaicker saved (PNG + YAML with
// the origin pose) and a surface PLY (as `endoscan stereo` writes it), to PLY and PCD.
#include "commands.hpp"
#include "fusion3d_component.hpp"
#include "scan_evaluation.hpp"

#include "endoscan/fusion/cloud_files.hpp"
#include "endoscan/fusion/mosaic_fusion.hpp"
#include "endoscan/stereo/ply_writer.hpp"

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace endoscan::cli {
namespace {

namespace fs = std::filesystem;

struct FuseCliOptions {
  std::string mosaics_dir;
  std::string surface_ply;
  std::string out_dir = "out/fusion";
  int stride_px = 1;
  long max_points_per_region = 20'000'000;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

// The mosaicker's YAML beside the PNG: scale, origin pixel, origin pose (see save_region()).
core::Status load_saved_mosaic(const fs::path& png, fusion::MosaicView* view) {
  const fs::path yaml_path = fs::path(png).replace_extension(".yaml");
  try {
    const YAML::Node y = YAML::LoadFile(yaml_path.string());
    view->region_id = y["region_id"].as<std::string>();
    view->um_per_px = y["um_per_pixel"].as<double>();
    view->origin_px = cv::Point2d(y["origin_x_px"].as<double>(), y["origin_y_px"].as<double>());
    view->origin_known = y["origin_pose_known"].as<bool>() && y["origin_pose"];
    if (view->origin_known) {
      const auto p = y["origin_pose"]["position_m"].as<std::vector<double>>();
      const auto q = y["origin_pose"]["orientation_xyzw"].as<std::vector<double>>();
      if (p.size() != 3 || q.size() != 4) return core::Status::error(yaml_path.string() + ": origin_pose is malformed");
      view->T_camera_image = Eigen::Isometry3d::Identity();
      view->T_camera_image.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
      view->T_camera_image.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    }
  } catch (const YAML::Exception& e) {
    return core::Status::error(yaml_path.string() + ": " + e.what() + " (the mosaicker's YAML beside each PNG)");
  }
  view->image = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
  if (view->image.empty()) return core::Status::error("cannot read " + png.string());
  return core::Status::ok();
}

core::Status load_surface(const std::string& path, fusion::MosaicFusion* fusion) {
  stereo::SurfaceCloud cloud;
  if (core::Status s = stereo::read_ply(path, &cloud); !s) return s;
  const std::vector<fusion::SurfaceSample> samples = fusion::surface_samples(cloud);
  std::printf("surface: %zu points from %s\n", samples.size(), path.c_str());
  return fusion->set_surface(samples);
}

// Each saved region in turn; a region that cannot be laid is reported and skipped.
int fuse_regions(const std::vector<fs::path>& pngs, fusion::MosaicFusion* fusion) {
  int fused = 0;
  for (const fs::path& png : pngs) {
    fusion::MosaicView view;
    fusion::FusionUpdate update;
    core::Status s = load_saved_mosaic(png, &view);
    if (s) s = fusion->update(view, &update);
    if (!s) {
      std::fprintf(stderr, "warning: %s: %s\n", png.filename().c_str(), s.message().c_str());
      continue;
    }
    std::printf("%-12s %9zu points (stride %d px), %zu imaged pixels off the surface\n", view.region_id.c_str(),
                update.points, update.stride_px, update.off_surface);
    fused += update.points > 0 ? 1 : 0;
  }
  return fused;
}

int run_fuse(const FuseCliOptions& o) {
  fusion::FusionOptions options;
  options.stride_px = o.stride_px;
  options.max_points_per_region = static_cast<std::size_t>(o.max_points_per_region);
  fusion::MosaicFusion fusion;
  if (core::Status s = fusion.configure(options); !s) return fail(s.message());
  if (core::Status s = load_surface(o.surface_ply, &fusion); !s) return fail(s.message());
  std::vector<fs::path> pngs;
  for (const std::string& region : saved_mosaic_regions(o.mosaics_dir)) pngs.push_back(fs::path(o.mosaics_dir) / ("mosaic_" + region + ".png"));
  if (pngs.empty()) return fail("no mosaic_*.png in " + o.mosaics_dir + ": pass a mosaicker's save_dir");
  if (fuse_regions(pngs, &fusion) == 0) return fail("no region could be laid onto the surface (see the warnings)");
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  const std::vector<fusion::FusedPoint> points = fusion.points();
  for (const core::Status& s : {fusion::write_fused_ply(o.out_dir + "/fusion.ply", points),
                                fusion::write_fused_pcd(o.out_dir + "/fusion.pcd", points)}) {
    if (!s) return fail(s.message());
  }
  std::printf("%zu points in %s/fusion.ply and fusion.pcd (left camera frame, metres)\n", points.size(),
              o.out_dir.c_str());
  return 0;
}

}  // namespace

void add_fuse_command(CLI::App& app, Action* action) {
  auto o = std::make_shared<FuseCliOptions>();
  CLI::App* cmd = app.add_subcommand("fuse", "Lay saved mosaics onto a surface PLY: the 3-D fusion, to PLY and PCD");
  cmd->add_option("--mosaics", o->mosaics_dir, "Folder of mosaic_*.png + .yaml (a mosaicker's save_dir)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--surface", o->surface_ply, "The surface, a PLY with normals (endoscan stereo --out-cloud)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out_dir, "Write fusion.ply and fusion.pcd here")->capture_default_str();
  cmd->add_option("--stride", o->stride_px, "Fuse every this many mosaic pixels (1: each a point)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--max-points", o->max_points_per_region, "At most this many points per region")
      ->check(CLI::Range(1000L, 20'000'000L))
      ->capture_default_str();
  cmd->callback([o, action] { *action = [o] { return run_fuse(*o); }; });
}

}  // namespace endoscan::cli
