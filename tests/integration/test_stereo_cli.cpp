// `endoscan stereo` and `endoscan evaluate stereo` from the command line: real Middlebury
// data, the simulator's pair with its calibration, and every kind of bad input.
#include "child_process.hpp"

#include "endoscan/stereo/camera_calibration_yaml.hpp"
#include "endoscan/sim/camera_model.hpp"
#include "endoscan/stereo/ply_writer.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace {

using endoscan::test::ChildProcess;

const std::string kOpenCvData = "/usr/share/doc/opencv-doc/examples/data/";

class StereoCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/endoscan_stereo_cli_" + std::to_string(getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  /// Runs `endoscan stereo` with these arguments; returns the exit code, output in `output_`.
  int stereo(std::vector<std::string> args) {
    args.insert(args.begin(), {ENDOSCAN_EXE, "stereo"});
    ChildProcess run(args);
    const int code = run.wait(120.0);
    output_ = run.output();
    return code;
  }
  std::string dir_;
  std::string output_;
};

TEST_F(StereoCli, MiddleburyAloeDisparityMatchesTheGroundTruth) {
  ASSERT_EQ(stereo({"--left", kOpenCvData + "aloeL.jpg", "--right", kOpenCvData + "aloeR.jpg", "--method", "elas",
                    "--preset", "middlebury", "--disp-max", "255", "--out-disparity", path("d.tiff")}),
            0)
      << output_;
  const cv::Mat disparity = cv::imread(path("d.tiff"), cv::IMREAD_UNCHANGED);
  const cv::Mat truth = cv::imread(kOpenCvData + "aloeGT.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(disparity.type(), CV_32FC1);
  ASSERT_EQ(disparity.size(), truth.size());
  int known = 0, valid = 0, bad = 0;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      if (truth.at<std::uint8_t>(v, u) == 0) continue;
      ++known;
      const float d = disparity.at<float>(v, u);
      if (d <= 0.0F) continue;
      ++valid;
      if (std::abs(d - static_cast<float>(truth.at<std::uint8_t>(v, u))) > 3.0F) ++bad;
    }
  }
  EXPECT_GT(static_cast<double>(valid) / known, 0.85);
  EXPECT_LT(static_cast<double>(bad) / valid, 0.15);
}

TEST_F(StereoCli, SgbmWritesAFloatDisparityToo) {
  ASSERT_EQ(stereo({"--left", kOpenCvData + "aloeL.jpg", "--right", kOpenCvData + "aloeR.jpg", "--method", "sgbm",
                    "--disp-max", "255", "--out-disparity", path("s.tif")}),
            0)
      << output_;
  const cv::Mat disparity = cv::imread(path("s.tif"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(disparity.type(), CV_32FC1);
  double max_px = 0.0;
  cv::minMaxLoc(disparity, nullptr, &max_px);
  EXPECT_GT(max_px, 50.0);
  EXPECT_LE(max_px, 256.0);
}

TEST_F(StereoCli, BadInputGivesOneClearErrorAndExitTwo) {
  const std::string aloe_l = kOpenCvData + "aloeL.jpg", aloe_r = kOpenCvData + "aloeR.jpg";
  EXPECT_EQ(stereo({"--left", aloe_l, "--right", kOpenCvData + "left01.jpg", "--out-disparity", path("d.tiff")}), 2);
  EXPECT_NE(output_.find("differ in size"), std::string::npos) << output_;
  std::ofstream(path("empty.png")).close();
  EXPECT_EQ(stereo({"--left", path("empty.png"), "--right", aloe_r, "--out-disparity", path("d.tiff")}), 2);
  EXPECT_NE(output_.find("cannot read"), std::string::npos) << output_;
  EXPECT_EQ(stereo({"--left", path("missing.png"), "--right", aloe_r, "--out-disparity", path("d.tiff")}), 2);
  EXPECT_NE(output_.find("cannot read"), std::string::npos) << output_;
  EXPECT_EQ(stereo({"--left", aloe_l, "--right", aloe_r, "--disp-max", "2000", "--out-disparity", path("d.tiff")}), 2);
  EXPECT_NE(output_.find("image width"), std::string::npos) << output_;
  EXPECT_EQ(stereo({"--left", aloe_l, "--right", aloe_r, "--out-disparity", path("d.png")}), 2);
  EXPECT_NE(output_.find(".tif"), std::string::npos) << output_;
  EXPECT_EQ(stereo({"--left", aloe_l, "--right", aloe_r, "--out-disparity", path("d.tiff"), "--out-cloud", path("c.ply")}), 2);
  EXPECT_NE(output_.find("--calib"), std::string::npos) << output_;
  EXPECT_FALSE(std::filesystem::exists(path("d.tiff")));
}

TEST_F(StereoCli, UnrectifiedPairWithoutCalibrationIsRefused) {
  // The right image moved down by 12 rows: no longer rectified.
  const cv::Mat right = cv::imread(kOpenCvData + "aloeR.jpg");
  cv::Mat shifted(right.size(), right.type(), cv::Scalar::all(0));
  right(cv::Rect(0, 0, right.cols, right.rows - 12)).copyTo(shifted(cv::Rect(0, 12, right.cols, right.rows - 12)));
  cv::imwrite(path("right_shifted.png"), shifted);
  EXPECT_EQ(stereo({"--left", kOpenCvData + "aloeL.jpg", "--right", path("right_shifted.png"), "--out-disparity",
                    path("d.tiff")}),
            2);
  EXPECT_NE(output_.find("does not look rectified"), std::string::npos) << output_;
}

TEST_F(StereoCli, SimulatorPairWithCalibrationGivesTheTissueSurface) {
  ChildProcess snap({ENDOSCAN_EXE, "sim", "snapshot", "--scenario",
                     std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml", "--out", dir_});
  ASSERT_EQ(snap.wait(120.0), 0) << snap.output();
  ASSERT_EQ(stereo({"--left", path("left.png"), "--right", path("right.png"), "--calib", path("calibration.yaml"),
                    "--disp-max", "127",
                    "--out-disparity", path("d.tiff"), "--out-cloud", path("c.ply")}),
            0)
      << output_;
  endoscan::stereo::SurfaceCloud cloud;
  ASSERT_TRUE(endoscan::stereo::read_ply(path("c.ply"), &cloud));
  ASSERT_GT(cloud.points.size(), 8000U);  // the tissue fills about half the view
  // Each point against the true tissue depth on its line of sight (depth.tiff holds the
  // tissue alone; the instrument in view is the minority the quantiles leave out).
  const cv::Mat depth = cv::imread(path("depth.tiff"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_32FC1);
  const endoscan::sim::CameraModel left = endoscan::sim::make_stereo_camera().left;
  std::vector<double> errors_mm;
  for (const auto& p : cloud.points) {
    const auto pixel = left.project(endoscan::sim::Vec3(p.x, p.y, p.z));
    if (!pixel || !left.in_image(*pixel)) continue;
    const float truth = depth.at<float>(static_cast<int>(std::lround(pixel->y())), static_cast<int>(std::lround(pixel->x())));
    if (truth > 0.0F) errors_mm.push_back(std::abs(p.z - truth) * 1e3);
  }
  ASSERT_GT(errors_mm.size(), cloud.points.size() * 7 / 10);
  std::sort(errors_mm.begin(), errors_mm.end());
  EXPECT_LT(errors_mm[errors_mm.size() / 2], 0.3);
  EXPECT_LT(errors_mm[errors_mm.size() * 7 / 10], 0.6);
}

TEST(EvaluateStereoCli, ElasAndSgbmOnTheSimulatedTissueComeWithinAFractionOfAMillimetre) {
  const std::string json_path = "/tmp/endoscan_eval_stereo_" + std::to_string(getpid()) + ".json";
  ChildProcess run({ENDOSCAN_EXE, "evaluate", "stereo", "--scenario",
                    std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml", "--pairs", "1", "--json",
                    json_path});
  ASSERT_EQ(run.wait(120.0), 0) << run.output();
  std::ifstream in(json_path);
  const nlohmann::json results = nlohmann::json::parse(in);
  std::filesystem::remove(json_path);
  for (const char* method : {"elas", "sgbm"}) {
    const auto& r = results.at("methods").at(method);
    EXPECT_LT(r.at("mae_mm").get<double>(), 0.5) << method;
    EXPECT_GT(r.at("density").get<double>(), 0.85) << method;
    EXPECT_LT(std::abs(r.at("bias_mm").get<double>()), 0.3) << method;
    EXPECT_GT(r.at("ms_per_pair").get<double>(), 0.0) << method;
  }
  EXPECT_DOUBLE_EQ(results.at("paper").at("elas_mae_mm").get<double>(), 0.89);
}

}  // namespace
