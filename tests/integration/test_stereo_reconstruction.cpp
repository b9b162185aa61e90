// stereo_reconstruction as a real process beside the simulator: a request over DDS gives a
// latched surface that matches the simulated tissue, and a request nobody can serve yet is
// reported, kept, and served once the cameras start.
#include "child_process.hpp"
#include "surface_msgs.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/core/params.hpp"
#include "endoscan/sim/world.hpp"
#include "scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <optional>

namespace {

using endoscan::test::ChildProcess;
using Q = endoscan::core::QosProfile;

std::string scenario_file() { return std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml"; }

std::map<std::string, std::string> environment(int domain) {
  return {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}};
}

/// The latest cloud on /surface/points, received on the node's executor thread.
struct CloudInbox {
  std::mutex mutex;
  std::optional<sensor_msgs::msg::PointCloud2> cloud;
  int count = 0;
  void put(const sensor_msgs::msg::PointCloud2& msg) {
    std::lock_guard<std::mutex> lock(mutex);
    cloud = msg;
    ++count;
  }
  int received() {
    std::lock_guard<std::mutex> lock(mutex);
    return count;
  }
};

class StereoReconstructionProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = endoscan::test::random_domain_id();
    endoscan::core::ContextOptions options;
    options.domain_id = domain_;
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "surface_test", endoscan::core::Params());
    subscription_ = node_->create_subscription<sensor_msgs::msg::PointCloud2>(
        "/surface/points", Q::latched(), [this](const sensor_msgs::msg::PointCloud2& m) { inbox_.put(m); });
    request_ = node_->create_publisher<endoscan_msgs::msg::ScanRequest>("/scan/request", Q::default_profile());
    node_->start();
  }
  void TearDown() override { node_->stop(); }

  std::unique_ptr<ChildProcess> start_reconstruction() {
    return std::make_unique<ChildProcess>(
        std::vector<std::string>{ENDOSCAN_EXE, "run", "stereo_reconstruction", "-p", "threads:=1",
                                 "-p", "request_timeout_s:=3.0"},
        environment(domain_));
  }
  /// Publishes COMMAND_RECONSTRUCT every second until a cloud arrives (discovery takes a while).
  bool request_until_cloud(int timeout_s) {
    endoscan_msgs::msg::ScanRequest msg;
    msg.command(endoscan_msgs::msg::ScanRequest_Constants::COMMAND_RECONSTRUCT);
    const int before = inbox_.received();
    for (int waited_s = 0; waited_s < timeout_s; ++waited_s) {
      request_->publish(msg);
      if (endoscan::test::wait_until([&] { return inbox_.received() > before; }, 1.0)) return true;
    }
    return false;
  }

  int domain_ = 0;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  CloudInbox inbox_;
  std::shared_ptr<endoscan::core::Subscription<sensor_msgs::msg::PointCloud2>> subscription_;
  std::shared_ptr<endoscan::core::Publisher<endoscan_msgs::msg::ScanRequest>> request_;
};

/// The simulated tissue's true depth on each point's line of sight (the same world, built here).
std::vector<double> depth_errors_mm(const endoscan::stereo::SurfaceCloud& cloud) {
  endoscan::core::Params params = endoscan::core::ParameterFiles::load({scenario_file()}).for_node("sim");
  endoscan::sim::SimRates rates;
  endoscan::sim::World world(endoscan::sim::declare_scenario(params, &rates));
  const cv::Mat depth = world.render_tissue_depth();
  std::vector<double> errors;
  for (const auto& p : cloud.points) {
    const auto pixel = world.camera().left.project(endoscan::sim::Vec3(p.x, p.y, p.z));
    if (!pixel) continue;
    const float truth = depth.at<float>(static_cast<int>(std::lround(pixel->y())), static_cast<int>(std::lround(pixel->x())));
    if (truth > 0.0F) errors.push_back(std::abs(p.z - truth) * 1e3);
  }
  return errors;
}

TEST_F(StereoReconstructionProcess, RequestGivesALatchedSurfaceOnTheSimulatedTissue) {
  ChildProcess sim({ENDOSCAN_EXE, "sim", "--scenario", scenario_file(), "-p", "pcle.port:=0"}, environment(domain_));
  const auto reconstruction = start_reconstruction();
  ASSERT_TRUE(request_until_cloud(60)) << reconstruction->output() << sim.output();
  endoscan::stereo::SurfaceCloud cloud;
  {
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    EXPECT_EQ(inbox_.cloud->header().frame_id(), "camera");
    ASSERT_EQ(inbox_.cloud->fields().size(), 7U);
    EXPECT_EQ(inbox_.cloud->fields()[3].name(), "normal_x");
    ASSERT_TRUE(endoscan::stereo::from_point_cloud2(*inbox_.cloud, &cloud));
  }
  ASSERT_GT(cloud.points.size(), 8000U);  // the tissue fills about half the view
  for (const auto& p : cloud.points) {
    ASSERT_LE(p.normal_x * p.x + p.normal_y * p.y + p.normal_z * p.z, 0.0F)
        << "normal facing away at " << p.x << " " << p.y << " " << p.z << " n " << p.normal_x << " " << p.normal_y << " " << p.normal_z
        << " index " << (&p - cloud.points.data()) << " of " << cloud.points.size();
  }
  // The instrument is in view and is not tissue: judge by the median and a generous quantile.
  std::vector<double> errors = depth_errors_mm(cloud);
  ASSERT_GT(errors.size(), cloud.points.size() * 7 / 10);
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.3);
  EXPECT_LT(errors[errors.size() * 7 / 10], 0.6);

  // Latched: a subscriber that joins later gets the same surface.
  CloudInbox late;
  auto late_subscription = node_->create_subscription<sensor_msgs::msg::PointCloud2>(
      "/surface/points", Q::latched(), [&](const sensor_msgs::msg::PointCloud2& m) { late.put(m); });
  // (A repeated request may have rebuilt it meanwhile: compare with the latest one.)
  ASSERT_TRUE(endoscan::test::wait_until([&] { return late.received() > 0; }, 10.0));
  std::lock_guard<std::mutex> lock(late.mutex);
  std::lock_guard<std::mutex> lock_first(inbox_.mutex);
  EXPECT_EQ(late.cloud->width(), inbox_.cloud->width());
  EXPECT_EQ(late.cloud->header().stamp().nanosec(), inbox_.cloud->header().stamp().nanosec());
}

TEST_F(StereoReconstructionProcess, RequestWithoutCamerasIsReportedAndServedWhenTheyStart) {
  const auto reconstruction = start_reconstruction();
  EXPECT_FALSE(request_until_cloud(8));
  EXPECT_TRUE(endoscan::test::wait_until(
      [&] { return reconstruction->output().find("no stereo pair with equal stamps has arrived") != std::string::npos; }, 10.0))
      << reconstruction->output();
  EXPECT_TRUE(reconstruction->running());
  EXPECT_EQ(inbox_.received(), 0);
  // The request still waits: cameras that start late get it served without asking again.
  ChildProcess sim({ENDOSCAN_EXE, "sim", "--scenario", scenario_file(), "-p", "pcle.port:=0"}, environment(domain_));
  EXPECT_TRUE(endoscan::test::wait_until([&] { return inbox_.received() > 0; }, 60.0)) << reconstruction->output();
}

}  // namespace
