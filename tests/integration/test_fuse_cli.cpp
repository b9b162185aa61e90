// `endoscan fuse` from the command line: saved mosaics (PNG + the mosaicker's YAML) and a
// surface PLY (as `endoscan stereo --out-cloud` writes it) give fusion.ply and fusion.pcd, and
// so does a recording (`endoscan record`) of /mosaic/image, /mosaic/info and /surface/points;
// a folder without mosaics, a mosaic without an origin pose and a recording without a
// surface say why.
#include "child_process.hpp"
#include "phantom_cloud.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/stereo/ply_writer.hpp"
#include "surface_msgs.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;

class FuseCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("endoscan_fuse_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "mosaics");
    const endoscan::sim::Surface surface = endoscan::test::kidney_dome();
    const endoscan::stereo::SurfaceCloud cloud = endoscan::test::sampled_surface(surface, 2e-3);
    ASSERT_TRUE(endoscan::stereo::write_ply((dir_ / "surface.ply").string(), cloud));
    top_m_ = surface.height(0.0, 0.0);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A 100 x 80 px mosaic at 0.8 um a pixel, its origin on the dome's top, z_I into it.
  void save_mosaic(const std::string& region, bool origin_known) {
    ASSERT_TRUE(cv::imwrite((dir_ / "mosaics" / ("mosaic_" + region + ".png")).string(),
                            cv::Mat(80, 100, CV_8UC1, cv::Scalar(90))));
    std::ofstream yaml(dir_ / "mosaics" / ("mosaic_" + region + ".yaml"));
    yaml << "region_id: " << region << "\num_per_pixel: 0.8\nwidth_px: 100\nheight_px: 80\n"
         << "origin_x_px: 49.5\norigin_y_px: 39.5\nframe_count: 10\nframes_seen: 10\n"
         << "origin_pose_known: " << (origin_known ? "true" : "false") << "\n";
    if (origin_known) {
      yaml << "origin_pose:\n  position_m: [0, 0, " << top_m_ << "]\n  orientation_xyzw: [1, 0, 0, 0]\n";
    }
  }
  int run(std::string* output) {
    return run_fuse({"--mosaics", (dir_ / "mosaics").string(), "--surface", (dir_ / "surface.ply").string()}, output);
  }
  int run_fuse(std::vector<std::string> args, std::string* output) {
    args.insert(args.begin(), {ENDOSCAN_EXE, "fuse", "-o", (dir_ / "out").string()});
    endoscan::test::ChildProcess fuse(args);
    const int rc = fuse.wait(60.0);
    *output = fuse.output();
    return rc;
  }

  void expect_fused_files(int points) const {
    std::ifstream ply(dir_ / "out" / "fusion.ply");
    std::string header((std::istreambuf_iterator<char>(ply)), std::istreambuf_iterator<char>());
    EXPECT_NE(header.find("element vertex " + std::to_string(points)), std::string::npos);
    EXPECT_TRUE(fs::exists(dir_ / "out" / "fusion.pcd"));
  }

  fs::path dir_;
  double top_m_ = 0.0;
};

/// Records what the fusion3d component reads, published here as the mosaicker and the stereo
/// reconstruction would: a 100 x 80 px mosaic per region with its info of the same stamp.
class RecordedFusion : public FuseCli {
 protected:
  void record(const std::string& file, bool with_surface) {
    const int domain = endoscan::test::random_domain_id();
    endoscan::core::ContextOptions options;
    options.domain_id = domain;
    options.transport.localhost_only = true;
    std::unique_ptr<endoscan::core::Context> context;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context).is_ok());
    endoscan::core::Node node(*context, "fuse_test", endoscan::core::Params());
    using Q = endoscan::core::QosProfile;
    auto surface = node.create_publisher<sensor_msgs::msg::PointCloud2>("/surface/points", Q::latched());
    auto images = node.create_publisher<sensor_msgs::msg::Image>("/mosaic/image", Q::default_profile());
    auto infos = node.create_publisher<endoscan_msgs::msg::MosaicInfo>("/mosaic/info", Q::default_profile());
    if (with_surface) {
      surface->publish(endoscan::stereo::to_point_cloud2(
          endoscan::test::sampled_surface(endoscan::test::kidney_dome(), 2e-3), 1, "camera"));
    }
    endoscan::test::ChildProcess recorder({ENDOSCAN_EXE, "record", "/surface/points", "/mosaic/image", "/mosaic/info",
                                           "-o", file},
                                          {{"ROS_DOMAIN_ID", std::to_string(domain)}, {"ROS_LOCALHOST_ONLY", "1"}});
    ASSERT_TRUE(endoscan::test::wait_until([&] { return images->matched_count() > 0 && infos->matched_count() > 0; }, 20.0))
        << recorder.output();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the latched surface arrives
    // Region r1 twice, then r2 (no origin pose yet), each pair of one stamp, as the mosaicker sends them.
    int stamp_s = 0;
    for (const bool origin_known : {true, true, false}) {
      images->publish(mosaic_image(++stamp_s));
      infos->publish(mosaic_info(origin_known ? "r1" : "r2", stamp_s, origin_known));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    recorder.signal(SIGINT);
    ASSERT_EQ(recorder.wait(20.0), 0) << recorder.output();
  }
  static sensor_msgs::msg::Image mosaic_image(int stamp_s) {
    sensor_msgs::msg::Image image;
    image.header().stamp().sec(stamp_s);
    image.height(80);
    image.width(100);
    image.step(100);
    image.encoding("mono8");
    image.data(std::vector<std::uint8_t>(8000, 90));
    return image;
  }
  endoscan_msgs::msg::MosaicInfo mosaic_info(const std::string& region, int stamp_s, bool origin_known) const {
    endoscan_msgs::msg::MosaicInfo info;
    info.header().stamp().sec(stamp_s);
    info.region_id(region);
    info.um_per_pixel(0.8);
    info.width_px(100);
    info.height_px(80);
    info.origin_x_px(49.5);
    info.origin_y_px(39.5);
    info.origin_pose_known(origin_known);
    info.origin_pose().position().z(top_m_);
    info.origin_pose().orientation().x(1.0);  // z_I into the tissue, as the saved mosaics above
    return info;
  }
};

TEST_F(FuseCli, SavedMosaicsOnASurfaceGiveThePlyAndPcd) {
  save_mosaic("r1", true);
  save_mosaic("r2", false);  // no origin pose: skipped with a warning
  std::string output;
  ASSERT_EQ(run(&output), 0) << output;
  EXPECT_NE(output.find("r1"), std::string::npos) << output;
  EXPECT_NE(output.find("8000 points"), std::string::npos) << output;
  EXPECT_NE(output.find("no origin pose"), std::string::npos) << output;
  expect_fused_files(8000);
}

TEST_F(FuseCli, NoMosaicsOrNoneOnTheSurfaceIsAnErrorThatSaysWhy) {
  std::string output;
  EXPECT_EQ(run(&output), 2);
  EXPECT_NE(output.find("no mosaic_*.png"), std::string::npos) << output;
  save_mosaic("r2", false);
  EXPECT_EQ(run(&output), 2);
  EXPECT_NE(output.find("no region could be laid"), std::string::npos) << output;
}

}  // namespace

namespace {

TEST_F(RecordedFusion, ARecordingOfTheMosaicsAndTheSurfaceGivesThePlyAndPcd) {
  const std::string file = (dir_ / "fusion_inputs.mcap").string();
  record(file, true);
  std::string output;
  ASSERT_EQ(run_fuse({"--recording", file}, &output), 0) << output;
  EXPECT_NE(output.find("surface: "), std::string::npos) << output;
  EXPECT_NE(output.find("8000 points"), std::string::npos) << output;
  EXPECT_NE(output.find("no origin pose"), std::string::npos) << output;
  expect_fused_files(8000);
}

TEST_F(RecordedFusion, ARecordingWithoutASurfaceSaysToRecordItOrGiveAPly) {
  const std::string file = (dir_ / "no_surface.mcap").string();
  record(file, false);
  std::string output;
  EXPECT_EQ(run_fuse({"--recording", file}, &output), 2) << output;
  EXPECT_NE(output.find("has no /surface/points: record it too, or give --surface"), std::string::npos) << output;
  ASSERT_EQ(run_fuse({"--recording", file, "--surface", (dir_ / "surface.ply").string()}, &output), 0) << output;
  EXPECT_NE(output.find("8000 points"), std::string::npos) << output;
}

}  // namespace
