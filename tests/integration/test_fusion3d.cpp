// The fusion3d component in-process on a real Node and executor, fed over DDS: a surface on
// /surface/points (the simulator's kidney phantom, sampled 0.2 mm apart), mosaics on
// /mosaic/image + /mosaic/info. /fusion/cloud carries one point per mosaic pixel on the
// surface; a mosaic without its origin pose, a colour image and a region off the surface are
// refused and leave the cloud as it was; a second region adds its points; stopping writes the
// PLY and PCD.
#include "child_process.hpp"
#include "fusion3d_component.hpp"
#include "phantom_cloud.hpp"
#include "surface_msgs.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/geometry/pose_msgs.hpp"
#include "endoscan/sim/surface.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

namespace {

using endoscan::test::wait_until;
using Q = endoscan::core::QosProfile;
using endoscan_msgs::msg::MosaicInfo;
constexpr double kWaitS = 20.0;
constexpr int kSizePx = 120;
constexpr std::size_t kPixels = static_cast<std::size_t>(kSizePx) * kSizePx;

endoscan::sim::Surface phantom() { return endoscan::test::kidney_dome(); }

sensor_msgs::msg::PointCloud2 surface_msg(const endoscan::sim::Surface& surface) {
  return endoscan::stereo::to_point_cloud2(endoscan::test::sampled_surface(surface, 3e-3), 1, "camera");
}

/// The probe touching the surface at (x, y), its axis along the inward normal.
Eigen::Isometry3d touching_at(const endoscan::sim::Surface& surface, double x, double y) {
  const Eigen::Vector3d z = -surface.normal(x, y);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = Eigen::Vector3d::UnitY().cross(z).normalized();
  T.linear().col(1) = z.cross(T.linear().col(0));
  T.linear().col(2) = z;
  T.translation() = Eigen::Vector3d(x, y, surface.height(x, y));
  return T;
}

struct Mosaic {
  sensor_msgs::msg::Image image;
  MosaicInfo info;
};

Mosaic mosaic(const std::string& region, std::int64_t stamp_ns, const std::optional<Eigen::Isometry3d>& origin) {
  Mosaic m;
  m.image.header().stamp(endoscan::core::to_time_msg(stamp_ns));
  m.image.encoding("mono8");
  m.image.width(kSizePx);
  m.image.height(kSizePx);
  m.image.step(kSizePx);
  m.image.data().assign(kPixels, 100);
  m.info.header().stamp(endoscan::core::to_time_msg(stamp_ns));
  m.info.region_id(region);
  m.info.um_per_pixel(1.6);
  m.info.width_px(kSizePx);
  m.info.height_px(kSizePx);
  m.info.origin_x_px(0.5 * (kSizePx - 1));
  m.info.origin_y_px(0.5 * (kSizePx - 1));
  m.info.origin_pose_known(origin.has_value());
  if (origin) m.info.origin_pose(endoscan::geometry::to_pose_msg(*origin));
  return m;
}

class Fusion3dComponentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/endoscan_fusion3d_" + std::to_string(getpid());
    std::filesystem::remove_all(dir_);
    endoscan::core::ContextOptions options;
    options.domain_id = endoscan::test::random_domain_id();
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "fusion3d_test", endoscan::core::Params());
    surface_pub_ = node_->create_publisher<sensor_msgs::msg::PointCloud2>("/surface/points", Q::latched());
    image_pub_ = node_->create_publisher<sensor_msgs::msg::Image>("/mosaic/image", Q::sensor_data());
    info_pub_ = node_->create_publisher<MosaicInfo>("/mosaic/info", Q::default_profile());
    cloud_sub_ = node_->create_subscription<sensor_msgs::msg::PointCloud2>(
        "/fusion/cloud", Q::latched(), [this](const sensor_msgs::msg::PointCloud2& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          cloud_ = m;
          ++clouds_;
        });
    node_->start();
    endoscan::core::Params params("fusion3d", {});
    params.set("publish_rate_hz", "5.0", "test");
    params.set("export_dir", dir_, "test");
    fusion_node_ = std::make_unique<endoscan::core::Node>(*context_, "fusion3d", params);
    component_ = std::make_unique<endoscan::fusion::Fusion3dComponent>(*fusion_node_, fusion_node_->params());
    fusion_node_->params().check_all_declared();
    fusion_node_->start();
    ASSERT_TRUE(wait_until([&] {
      return surface_pub_->matched_count() > 0 && image_pub_->matched_count() > 0 && info_pub_->matched_count() > 0 &&
             cloud_sub_->matched_count() > 0;
    }, kWaitS));
  }
  void TearDown() override {
    stop_component();
    if (node_) node_->stop();
    std::filesystem::remove_all(dir_);
  }
  void stop_component() {
    if (fusion_node_) fusion_node_->stop();
    component_.reset();
    fusion_node_.reset();
  }
  void send(const Mosaic& m) {
    image_pub_->publish(m.image);
    info_pub_->publish(m.info);
  }
  std::optional<sensor_msgs::msg::PointCloud2> cloud_with(std::size_t points) {
    std::optional<sensor_msgs::msg::PointCloud2> found;
    wait_until([&] {
      std::lock_guard<std::mutex> lock(mutex_);
      if (cloud_ && cloud_->width() == points) found = cloud_;
      return found.has_value();
    }, kWaitS);
    return found;
  }
  int clouds() {
    std::lock_guard<std::mutex> lock(mutex_);
    return clouds_;
  }

  std::string dir_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  std::unique_ptr<endoscan::core::Node> fusion_node_;
  std::unique_ptr<endoscan::fusion::Fusion3dComponent> component_;
  std::shared_ptr<endoscan::core::Publisher<sensor_msgs::msg::PointCloud2>> surface_pub_;
  std::shared_ptr<endoscan::core::Publisher<sensor_msgs::msg::Image>> image_pub_;
  std::shared_ptr<endoscan::core::Publisher<MosaicInfo>> info_pub_;
  std::shared_ptr<endoscan::core::Subscription<sensor_msgs::msg::PointCloud2>> cloud_sub_;
  std::mutex mutex_;
  std::optional<sensor_msgs::msg::PointCloud2> cloud_;
  int clouds_ = 0;
};

TEST_F(Fusion3dComponentTest, MosaicsOnTheSurfaceBadOnesRefusedAndTheCloudSaved) {
  const auto surface = phantom();
  send(mosaic("r1", 10, touching_at(surface, 0.0, 0.0)));  // before any surface: refused
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // the 5 Hz timer has tried it
  EXPECT_EQ(clouds(), 0);
  surface_pub_->publish(surface_msg(surface));
  send(mosaic("r1", 20, touching_at(surface, 0.001, 0.0)));
  const auto first = cloud_with(kPixels);
  ASSERT_TRUE(first) << "no /fusion/cloud with one point per mosaic pixel";
  EXPECT_EQ(first->header().frame_id(), "camera");
  ASSERT_EQ(first->point_step(), 16U);
  // Each point on the surface it was laid onto (within the 8-point plane's sag, a few um).
  double worst_m = 0.0;
  for (std::size_t i = 0; i < first->width(); ++i) {
    float xyz[3];
    std::memcpy(xyz, first->data().data() + i * 16, sizeof(xyz));
    worst_m = std::max(worst_m, std::abs(static_cast<double>(xyz[2]) - surface.height(xyz[0], xyz[1])));
  }
  EXPECT_LT(worst_m, 10e-6);
  // No origin pose, a colour image, a region off the surface: the cloud stays as it was.
  send(mosaic("r2", 30, std::nullopt));
  Mosaic colour = mosaic("r2", 40, touching_at(surface, -0.001, 0.0));
  colour.image.encoding("rgb8");
  send(colour);
  send(mosaic("far", 50, touching_at(surface, 0.009, 0.0)));
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ASSERT_TRUE(cloud_);
    EXPECT_EQ(cloud_->width(), static_cast<std::uint32_t>(kPixels));
  }
  send(mosaic("r2", 60, touching_at(surface, -0.001, 0.0)));  // a second region
  ASSERT_TRUE(cloud_with(2 * kPixels)) << "the second region's points did not join the cloud";
  stop_component();
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/fusion.ply"));
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/fusion.pcd"));
}

}  // namespace
