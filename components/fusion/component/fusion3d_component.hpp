#pragma once
/// @file fusion3d_component.hpp
/// The `fusion3d` component: /mosaic/image + /mosaic/info + /surface/points -> /fusion/cloud.

#include "endoscan/core/component.hpp"
#include "endoscan/fusion/mosaic_fusion.hpp"
#include "endoscan/stereo/surface_cloud.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::fusion {

/// A thin DDS shell around MosaicFusion. The surface (/surface/points, transient local) is
/// indexed once per message. Each /mosaic/image is paired with the /mosaic/info of the same
/// stamp (its scale, origin pixel and origin pose T_C^I); a timer at publish_rate_hz lays each
/// region's newest pair onto the surface as that region's points (the mosaicker sends 5 a
/// second; laying fewer costs less and the cloud shows no less) and publishes every region's
/// points on /fusion/cloud (reliable, transient local; float32 x y z intensity, in the
/// surface's frame) when something changed. A mosaic
/// before its origin pose, before any surface, or off the surface is logged with the reason
/// (throttled) and leaves the cloud as it was. With export_dir set, stopping writes the cloud
/// as fusion.ply and fusion.pcd there.
class Fusion3dComponent : public core::Component {
 public:
  Fusion3dComponent(core::Node& node, const core::Params& params);
  ~Fusion3dComponent() override;
  Fusion3dComponent(const Fusion3dComponent&) = delete;
  Fusion3dComponent& operator=(const Fusion3dComponent&) = delete;

 private:
  FusionOptions declare_options(const core::Params& params) const;
  void on_surface(const sensor_msgs::msg::PointCloud2& msg);
  void on_info(const endoscan_msgs::msg::MosaicInfo& msg);
  void on_image(const sensor_msgs::msg::Image& msg);
  void pair_if_matched();
  void fuse_pending();
  void report(const std::string& region_id, const core::Status& status, const FusionUpdate& update);
  void publish_cloud();
  void log_summary();
  void export_files() const;

  core::Node& node_;
  MosaicFusion fusion_;
  std::string frame_id_ = "camera";
  std::string export_dir_;
  std::optional<sensor_msgs::msg::Image> image_;
  std::optional<endoscan_msgs::msg::MosaicInfo> info_;
  /// Each region's newest image and info of one stamp, not yet laid.
  std::map<std::string, std::pair<sensor_msgs::msg::Image, endoscan_msgs::msg::MosaicInfo>> pending_;
  bool changed_ = false;
  std::int64_t newest_stamp_ns_ = 0;
  std::uint64_t updates_ = 0;
  std::uint64_t refused_ = 0;
  double update_ms_sum_ = 0.0;
  double update_ms_max_ = 0.0;
  std::string last_refusal_;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::PointCloud2>> cloud_pub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::PointCloud2>> surface_sub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::MosaicInfo>> info_sub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::Image>> image_sub_;
  std::shared_ptr<core::Timer> publish_timer_;
  std::shared_ptr<core::Timer> stats_timer_;
};

/// A /mosaic/image with the /mosaic/info of its stamp as the fusion takes it: the image as a
/// view of the message's pixels (mono8 only; the message must outlive the view), its scale,
/// origin pixel and origin pose. Used live and by `endoscan fuse --recording`.
core::Status mosaic_view(const sensor_msgs::msg::Image& image, const endoscan_msgs::msg::MosaicInfo& info,
                         MosaicView* out);

/// The surface's points with a usable normal (finite, not zero), normals made unit: what the
/// fusion lays mosaics onto, from /surface/points or a surface PLY.
std::vector<SurfaceSample> surface_samples(const stereo::SurfaceCloud& cloud);

/// The fused points as PointCloud2: float32 x, y, z, intensity (0-255), 16 bytes a point,
/// little-endian, unorganised, dense.
sensor_msgs::msg::PointCloud2 to_fused_cloud_msg(const std::vector<FusedPoint>& points, std::int64_t stamp_ns,
                                                 const std::string& frame_id);

}  // namespace endoscan::fusion
