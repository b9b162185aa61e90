// `endoscan fuse`: the 3-D fusion offline, to PLY and PCD, from the mosaics a mosaicker saved
// (PNG + YAML with the origin pose) and a surface PLY (as `endoscan stereo` writes it), or from
// a recording of /mosaic/image, /mosaic/info and /surface/points (`endoscan record`).
#include "commands.hpp"
#include "fusion3d_component.hpp"
#include "scan_evaluation.hpp"

#include "recorded_message.hpp"
#include "surface_msgs.hpp"

#include "endoscan/bag/mcap_reader.hpp"
#include "endoscan/fusion/cloud_files.hpp"
#include "endoscan/fusion/mosaic_fusion.hpp"
#include "endoscan/stereo/ply_writer.hpp"

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::cli {
namespace {

namespace fs = std::filesystem;

struct FuseCliOptions {
  std::string mosaics_dir;
  std::string recording;
  std::string surface_ply;
  std::string out_dir = "out/fusion";
  int stride_px = 1;
  long max_points_per_region = 20'000'000;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

// For the counting functions: the error printed, and -1 (not a count) returned.
int failed(const std::string& message) {
  fail(message);
  return -1;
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

// Lays one region, loaded as `loaded` says, and reports it; true when it gave points. A
// region that cannot be laid is reported under `name` and skipped.
bool lay_region(const std::string& name, core::Status loaded, const fusion::MosaicView& view,
                fusion::MosaicFusion* fusion) {
  fusion::FusionUpdate update;
  if (loaded) loaded = fusion->update(view, &update);
  if (!loaded) {
    std::fprintf(stderr, "warning: %s: %s\n", name.c_str(), loaded.message().c_str());
    return false;
  }
  std::printf("%-12s %9zu points (stride %d px), %zu imaged pixels off the surface\n", view.region_id.c_str(),
              update.points, update.stride_px, update.off_surface);
  return update.points > 0;
}

// Each saved region in turn.
int fuse_regions(const std::vector<fs::path>& pngs, fusion::MosaicFusion* fusion) {
  int fused = 0;
  for (const fs::path& png : pngs) {
    fusion::MosaicView view;
    const core::Status loaded = load_saved_mosaic(png, &view);
    fused += lay_region(png.filename().string(), loaded, view, fusion) ? 1 : 0;
  }
  return fused;
}

/// What the fusion3d component would have had at the end of a recording: the newest surface,
/// and each region's newest /mosaic/image with the /mosaic/info of its stamp.
struct RecordedFusionInputs {
  std::optional<sensor_msgs::msg::PointCloud2> surface;
  std::map<std::string, std::pair<sensor_msgs::msg::Image, endoscan_msgs::msg::MosaicInfo>> regions;
  std::size_t images = 0, infos = 0, undecodable = 0;
};

/// Images and infos waiting for their partner of the same stamp. A recording's file order
/// can put several images before their infos (two topics, two callbacks), so a few of each
/// are kept, not only the newest as live.
struct UnpairedMosaics {
  static constexpr std::size_t kKept = 16;
  std::map<std::int64_t, sensor_msgs::msg::Image> images;
  std::map<std::int64_t, endoscan_msgs::msg::MosaicInfo> infos;
};

template <class Message>
void keep_unpaired(std::int64_t stamp_ns, Message message, std::map<std::int64_t, Message>* waiting) {
  (*waiting)[stamp_ns] = std::move(message);
  if (waiting->size() > UnpairedMosaics::kKept) waiting->erase(waiting->begin());
}

void pair_by_stamp(std::int64_t stamp_ns, UnpairedMosaics* unpaired, RecordedFusionInputs* in) {
  const auto image = unpaired->images.find(stamp_ns);
  const auto info = unpaired->infos.find(stamp_ns);
  if (image == unpaired->images.end() || info == unpaired->infos.end()) return;
  in->regions[info->second.region_id()] = {std::move(image->second), info->second};
  unpaired->images.erase(image);
  unpaired->infos.erase(info);
}

// One recorded message into the inputs.
void add_recorded(const std::string& topic, const bag::McapMessageView& m, RecordedFusionInputs* in,
                  UnpairedMosaics* unpaired) {
  core::Status s;
  if (topic == "/surface/points") {
    sensor_msgs::msg::PointCloud2 cloud;
    if (s = bag::decode_recorded(m, &cloud); s) in->surface = std::move(cloud);
  } else if (topic == "/mosaic/image") {
    sensor_msgs::msg::Image image;
    if (s = bag::decode_recorded(m, &image); s) {
      const std::int64_t stamp_ns = core::from_time_msg(image.header().stamp());
      keep_unpaired(stamp_ns, std::move(image), &unpaired->images);
      ++in->images;
      pair_by_stamp(stamp_ns, unpaired, in);
    }
  } else if (topic == "/mosaic/info") {
    endoscan_msgs::msg::MosaicInfo info;
    if (s = bag::decode_recorded(m, &info); s) {
      const std::int64_t stamp_ns = core::from_time_msg(info.header().stamp());
      keep_unpaired(stamp_ns, std::move(info), &unpaired->infos);
      ++in->infos;
      pair_by_stamp(stamp_ns, unpaired, in);
    }
  }
  if (!s) ++in->undecodable;
}

core::Status read_recorded_inputs(const std::string& path, RecordedFusionInputs* in) {
  bag::McapReader reader;
  if (core::Status s = reader.open(path); !s) return s;
  UnpairedMosaics unpaired;
  const core::Status read = reader.read_messages([&](const bag::McapMessageView& m) {
    add_recorded(reader.channels().at(m.channel_id).topic, m, in, &unpaired);
    return true;
  });
  // A recording cut off by a kill is fused as far as it goes.
  if (!read) std::fprintf(stderr, "warning: %s\n", read.message().c_str());
  std::printf("%s: %zu mosaic images, %zu infos, %zu regions, %s\n", path.c_str(), in->images, in->infos,
              in->regions.size(), in->surface ? "a surface" : "no surface");
  if (in->undecodable > 0) std::fprintf(stderr, "warning: %zu messages did not decode\n", in->undecodable);
  if (in->regions.empty()) {
    return core::Status::error(path + " has no /mosaic/image with a /mosaic/info of its stamp: record both");
  }
  return core::Status::ok();
}

core::Status load_recorded_surface(const RecordedFusionInputs& in, const std::string& path, fusion::MosaicFusion* fusion) {
  if (!in.surface) {
    return core::Status::error(path + " has no /surface/points: record it too, or give --surface F.ply");
  }
  stereo::SurfaceCloud cloud;
  if (core::Status s = stereo::from_point_cloud2(*in.surface, &cloud); !s) return s;
  std::printf("surface: %zu points from the recording\n", cloud.points.size());
  return fusion->set_surface(fusion::surface_samples(cloud));
}

int fuse_recorded_regions(const RecordedFusionInputs& in, fusion::MosaicFusion* fusion) {
  int fused = 0;
  for (const auto& [region_id, pair] : in.regions) {
    fusion::MosaicView view;
    const core::Status loaded = fusion::mosaic_view(pair.first, pair.second, &view);
    fused += lay_region(region_id, loaded, view, fusion) ? 1 : 0;
  }
  return fused;
}

int fuse_inputs(const FuseCliOptions& o, fusion::MosaicFusion* fusion) {
  if (!o.recording.empty()) {
    RecordedFusionInputs in;
    core::Status s = read_recorded_inputs(o.recording, &in);
    if (s) s = o.surface_ply.empty() ? load_recorded_surface(in, o.recording, fusion) : load_surface(o.surface_ply, fusion);
    if (!s) return failed(s.message());
    return fuse_recorded_regions(in, fusion);
  }
  if (o.surface_ply.empty()) return failed("--mosaics needs --surface F.ply");
  if (core::Status s = load_surface(o.surface_ply, fusion); !s) return failed(s.message());
  std::vector<fs::path> pngs;
  for (const std::string& region : saved_mosaic_regions(o.mosaics_dir)) pngs.push_back(fs::path(o.mosaics_dir) / ("mosaic_" + region + ".png"));
  if (pngs.empty()) return failed("no mosaic_*.png in " + o.mosaics_dir + ": pass a mosaicker's save_dir");
  return fuse_regions(pngs, fusion);
}

int run_fuse(const FuseCliOptions& o) {
  fusion::FusionOptions options;
  options.stride_px = o.stride_px;
  options.max_points_per_region = static_cast<std::size_t>(o.max_points_per_region);
  fusion::MosaicFusion fusion;
  if (core::Status s = fusion.configure(options); !s) return fail(s.message());
  const int fused = fuse_inputs(o, &fusion);
  if (fused < 0) return 2;
  if (fused == 0) return fail("no region could be laid onto the surface (see the warnings)");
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
  CLI::Option* mosaics = cmd->add_option("--mosaics", o->mosaics_dir, "Folder of mosaic_*.png + .yaml (a mosaicker's save_dir)")
      ->check(CLI::ExistingDirectory);
  CLI::Option* recording = cmd->add_option("--recording", o->recording,
                                           "An MCAP recording of /mosaic/image, /mosaic/info and /surface/points")
      ->check(CLI::ExistingFile)
      ->excludes(mosaics);
  mosaics->excludes(recording);
  cmd->add_option("--surface", o->surface_ply,
                  "The surface, a PLY with normals (endoscan stereo --out-cloud); with --recording: instead of its /surface/points")
      ->check(CLI::ExistingFile);

  cmd->add_option("-o,--out", o->out_dir, "Write fusion.ply and fusion.pcd here")->capture_default_str();
  cmd->add_option("--stride", o->stride_px, "Fuse every this many mosaic pixels (1: each a point)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--max-points", o->max_points_per_region, "At most this many points per region")
      ->check(CLI::Range(1000L, 20'000'000L))
      ->capture_default_str();
  cmd->callback([o, action] {
    if (o->mosaics_dir.empty() && o->recording.empty()) {
      throw CLI::ValidationError("fuse", "give --mosaics DIR (with --surface) or --recording F.mcap");
    }
    *action = [o] { return run_fuse(*o); };
  });
}

}  // namespace endoscan::cli
