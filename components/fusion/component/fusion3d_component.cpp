#include "fusion3d_component.hpp"

#include "endoscan/fusion/cloud_files.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "surface_msgs.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <filesystem>

namespace endoscan::fusion {
namespace {

using Q = core::QosProfile;
constexpr std::uint32_t kPointStep = 4 * sizeof(float);
constexpr std::array<const char*, 4> kFieldNames{"x", "y", "z", "intensity"};

/// The image's pixels as a view (no copy): mono8 only, rows of `step` bytes.
core::Status image_view(const sensor_msgs::msg::Image& msg, cv::Mat* out) {
  const auto rows = static_cast<int>(msg.height());
  const auto cols = static_cast<int>(msg.width());
  if (msg.encoding() != "mono8" || rows == 0 || cols == 0 || msg.step() < msg.width() ||
      msg.data().size() < static_cast<std::size_t>(rows) * msg.step()) {
    return core::Status::error("/mosaic/image is not a mono8 image of its stated size (encoding '" +
                               msg.encoding() + "')");
  }
  *out = cv::Mat(rows, cols, CV_8UC1, const_cast<std::uint8_t*>(msg.data().data()), msg.step());
  return core::Status::ok();
}

}  // namespace

core::Status mosaic_view(const sensor_msgs::msg::Image& image, const endoscan_msgs::msg::MosaicInfo& info,
                         MosaicView* out) {
  out->region_id = info.region_id();
  out->um_per_px = info.um_per_pixel();
  out->origin_px = cv::Point2d(info.origin_x_px(), info.origin_y_px());
  out->origin_known = info.origin_pose_known() && geometry::from_pose_msg(info.origin_pose(), &out->T_camera_image);
  return image_view(image, &out->image);
}

std::vector<SurfaceSample> surface_samples(const stereo::SurfaceCloud& cloud) {
  std::vector<SurfaceSample> samples;
  samples.reserve(cloud.points.size());
  for (const stereo::SurfacePoint& p : cloud.points) {
    SurfaceSample s;
    s.point = Eigen::Vector3f(p.x, p.y, p.z);
    s.normal = Eigen::Vector3f(p.normal_x, p.normal_y, p.normal_z);
    if (!s.point.allFinite() || !s.normal.allFinite() || s.normal.norm() < 0.5F) continue;
    s.normal.normalize();
    samples.push_back(s);
  }
  return samples;
}

sensor_msgs::msg::PointCloud2 to_fused_cloud_msg(const std::vector<FusedPoint>& points, std::int64_t stamp_ns,
                                                 const std::string& frame_id) {
  sensor_msgs::msg::PointCloud2 msg =
      stereo::float_cloud_msg({kFieldNames.begin(), kFieldNames.end()}, points.size(), stamp_ns, frame_id);
  std::uint8_t* out = msg.data().data();
  for (const FusedPoint& p : points) {
    const std::array<float, 4> values{p.xyz.x(), p.xyz.y(), p.xyz.z(), static_cast<float>(p.intensity)};
    std::memcpy(out, values.data(), kPointStep);
    out += kPointStep;
  }
  return msg;
}

Fusion3dComponent::Fusion3dComponent(core::Node& node, const core::Params& params) : node_(node) {
  if (core::Status s = fusion_.configure(declare_options(params)); !s) {
    throw core::ParameterError(params.node_name() + ": " + s.message());
  }
  frame_id_ = params.declare("frame_id", frame_id_, "Frame of /fusion/cloud when no surface has come yet");
  export_dir_ = params.declare("export_dir", export_dir_,
                               "Write fusion.ply and fusion.pcd here on stop (empty: off)");
  const double rate_hz = params.declare("publish_rate_hz", 1.0, "/fusion/cloud at most this often, when changed, Hz",
                                        core::Range{0.1, 10.0});
  const double stats_period_s = params.declare("stats_period_s", 10.0, "One-line summary this often, s",
                                               core::Range{1.0, 3600.0});
  cloud_pub_ = node.create_publisher<sensor_msgs::msg::PointCloud2>("/fusion/cloud", Q::latched());
  surface_sub_ = node.create_subscription<sensor_msgs::msg::PointCloud2>(
      "/surface/points", Q::latched(), [this](const sensor_msgs::msg::PointCloud2& m) { on_surface(m); });
  info_sub_ = node.create_subscription<endoscan_msgs::msg::MosaicInfo>(
      "/mosaic/info", Q::default_profile(), [this](const endoscan_msgs::msg::MosaicInfo& m) { on_info(m); });
  image_sub_ = node.create_subscription<sensor_msgs::msg::Image>(
      "/mosaic/image", Q::sensor_data(), [this](const sensor_msgs::msg::Image& m) { on_image(m); });
  publish_timer_ = node.create_timer(1.0 / rate_hz, [this] { publish_cloud(); });
  stats_timer_ = node.create_timer(stats_period_s, [this] { log_summary(); });
}

Fusion3dComponent::~Fusion3dComponent() {
  try {
    fuse_pending();  // the newest mosaics, which the timer has not laid yet
    export_files();
  } catch (const std::exception& e) {
    node_.log().error("exporting the fused cloud on stop failed: {}", e.what());
  }
}

FusionOptions Fusion3dComponent::declare_options(const core::Params& params) const {
  FusionOptions o;
  o.stride_px = params.declare("stride_px", o.stride_px, "Fuse every this many mosaic pixels (1: each pixel a point)",
                               core::Range{1, 64});
  o.min_intensity = params.declare("min_intensity", o.min_intensity,
                                   "Mosaic pixels darker than this are not fused (0 = never imaged)", core::Range{0, 255});
  o.max_points_per_region = static_cast<std::size_t>(
      params.declare("max_points_per_region", static_cast<std::int64_t>(250000),
                     "At most this many points per region: the stride grows to keep within it",
                     core::Range{1000, 2e7}));
  o.project.neighbours = params.declare("neighbours", o.project.neighbours,
                                        "Surface points averaged into the local plane a pixel is laid on",
                                        core::Range{1, 64});
  o.project.max_gap_mm = params.declare("max_gap_mm", o.project.max_gap_mm,
                                        "No surface point this near: the pixel is off the surface, mm",
                                        core::Range{0.01, 100.0});
  o.project.max_incidence_deg = params.declare("max_incidence_deg", o.project.max_incidence_deg,
                                               "The probe's axis more oblique to the surface: not laid, deg",
                                               core::Range{0.0, 89.0});
  return o;
}

void Fusion3dComponent::on_surface(const sensor_msgs::msg::PointCloud2& msg) {
  stereo::SurfaceCloud cloud;
  core::Status s = stereo::from_point_cloud2(msg, &cloud);
  if (s) s = fusion_.set_surface(surface_samples(cloud));
  if (!s) {
    node_.log().warn("/surface/points not usable: {}; the fusion waits for the next reconstruction", s.message());
    return;
  }
  frame_id_ = msg.header().frame_id();
  node_.log().info("surface of {} points indexed; each region is laid onto it from its next mosaic", cloud.points.size());
}

void Fusion3dComponent::on_info(const endoscan_msgs::msg::MosaicInfo& msg) {
  info_ = msg;
  pair_if_matched();
}

void Fusion3dComponent::on_image(const sensor_msgs::msg::Image& msg) {
  image_ = msg;
  pair_if_matched();
}

// The mosaicker publishes each image with an info of the same stamp; either may come first.
void Fusion3dComponent::pair_if_matched() {
  if (!image_ || !info_ || image_->header().stamp() != info_->header().stamp()) return;
  pending_[info_->region_id()] = {std::move(*image_), *info_};
  image_.reset();
}

void Fusion3dComponent::fuse_pending() {
  for (const auto& [region_id, pair] : pending_) {
    const auto& [image, info] = pair;
    MosaicView view;
    FusionUpdate update;
    const auto start = std::chrono::steady_clock::now();
    core::Status s = mosaic_view(image, info, &view);
    if (s) s = fusion_.update(view, &update);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    report(region_id, s, update);
    if (!s) continue;
    update_ms_sum_ += ms;
    update_ms_max_ = std::max(update_ms_max_, ms);
    newest_stamp_ns_ = std::max(newest_stamp_ns_, core::from_time_msg(image.header().stamp()));
  }
  pending_.clear();
}

void Fusion3dComponent::report(const std::string& region_id, const core::Status& status, const FusionUpdate& update) {
  if (!status) {
    ++refused_;
    if (status.message() != last_refusal_) node_.log().warn("{}", status.message());
    last_refusal_ = status.message();
    return;
  }
  ++updates_;
  changed_ = true;
  last_refusal_.clear();
  if (update.points == 0 && update.off_surface > 0) {
    node_.log().warn("region {}: none of its {} imaged pixels is over the reconstructed surface (no surface point "
                     "within max_gap_mm): reconstruct the region, or raise max_gap_mm",
                     region_id, update.off_surface);
  }
}

void Fusion3dComponent::publish_cloud() {
  fuse_pending();
  if (!changed_) return;
  changed_ = false;
  cloud_pub_->publish(to_fused_cloud_msg(fusion_.points(), newest_stamp_ns_, frame_id_));
}

void Fusion3dComponent::log_summary() {
  if (updates_ == 0 && refused_ == 0) return;
  std::size_t points = 0;
  for (const auto& [region, p] : fusion_.regions()) points += p.size();
  node_.log().info("{} mosaic updates fused ({} refused), {} regions, {} points; update cost mean {:.1f} ms max {:.1f} ms",
                   updates_, refused_, fusion_.regions().size(), points,
                   updates_ > 0 ? update_ms_sum_ / static_cast<double>(updates_) : 0.0, update_ms_max_);
  updates_ = refused_ = 0;
  update_ms_sum_ = update_ms_max_ = 0.0;
}

void Fusion3dComponent::export_files() const {
  if (export_dir_.empty() || fusion_.regions().empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(export_dir_, ec);
  const std::vector<FusedPoint> points = fusion_.points();
  for (const auto& [name, status] : {std::pair{"fusion.ply", write_fused_ply(export_dir_ + "/fusion.ply", points)},
                                     std::pair{"fusion.pcd", write_fused_pcd(export_dir_ + "/fusion.pcd", points)}}) {
    if (status) {
      node_.log().info("fused cloud ({} points) saved as {}/{}", points.size(), export_dir_, name);
    } else {
      node_.log().error("{}", status.message());
    }
  }
}

}  // namespace endoscan::fusion
