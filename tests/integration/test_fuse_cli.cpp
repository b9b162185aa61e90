// `endoscan fuse` from the command line: saved mosaics (PNG + the mosaicker's YAML) and a
// surface PLY (as `endoscan stereo --out-cloud` writes it) give fusion.ply and fusion.pcd; a
// folder without mosaics and a mosaic without an origin pose say why.
#include "child_process.hpp"
#include "phantom_cloud.hpp"

#include "endoscan/stereo/ply_writer.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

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
    endoscan::test::ChildProcess fuse({ENDOSCAN_EXE, "fuse", "--mosaics", (dir_ / "mosaics").string(), "--surface",
                                       (dir_ / "surface.ply").string(), "-o", (dir_ / "out").string()});
    const int rc = fuse.wait(60.0);
    *output = fuse.output();
    return rc;
  }

  fs::path dir_;
  double top_m_ = 0.0;
};

TEST_F(FuseCli, SavedMosaicsOnASurfaceGiveThePlyAndPcd) {
  save_mosaic("r1", true);
  save_mosaic("r2", false);  // no origin pose: skipped with a warning
  std::string output;
  ASSERT_EQ(run(&output), 0) << output;
  EXPECT_NE(output.find("r1"), std::string::npos) << output;
  EXPECT_NE(output.find("8000 points"), std::string::npos) << output;
  EXPECT_NE(output.find("no origin pose"), std::string::npos) << output;
  std::ifstream ply(dir_ / "out" / "fusion.ply");
  std::string header((std::istreambuf_iterator<char>(ply)), std::istreambuf_iterator<char>());
  EXPECT_NE(header.find("element vertex 8000"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "fusion.pcd"));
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
