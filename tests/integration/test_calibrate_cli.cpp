// `endoscan calibrate stereo` end to end: the simulator renders a chessboard set, the CLI
// calibrates it and writes the YAML files, checked against the simulator's true geometry.
#include "child_process.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>

namespace {

using endoscan::test::ChildProcess;

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/endoscan_calibrate_cli_" + std::to_string(getpid());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(CalibrateCli, SimulatedSetCalibratesToTheTrueBaseline) {
  ChildProcess render({ENDOSCAN_EXE, "sim", "calibration-images", "--out", dir_, "--views", "12"});
  ASSERT_EQ(render.wait(90.0), 0) << render.output();
  ASSERT_TRUE(std::filesystem::exists(dir_ + "/left12.png"));
  ASSERT_TRUE(std::filesystem::exists(dir_ + "/right12.png"));
  ASSERT_TRUE(std::filesystem::exists(dir_ + "/truth.yaml"));

  const std::string out = dir_ + "/calib/stereo.yaml";
  ChildProcess calibrate({ENDOSCAN_EXE, "calibrate", "stereo", "--left", dir_ + "/left*.png",
                          "--right", dir_ + "/right*.png", "--board", "9x6", "--square-mm", "3",
                          "--out", out});
  ASSERT_EQ(calibrate.wait(90.0), 0) << calibrate.output();
  EXPECT_NE(calibrate.output().find("views used 12 of 12"), std::string::npos) << calibrate.output();
  EXPECT_NE(calibrate.output().find("right12.png"), std::string::npos) << calibrate.output();

  const YAML::Node stereo = YAML::LoadFile(out);
  const double tx_m = stereo["stereo"]["translation_m"][0].as<double>();
  EXPECT_NEAR(tx_m, -0.005, 0.00005);
  EXPECT_LT(stereo["stereo"]["rms_px"].as<double>(), 0.2);
  const YAML::Node right = YAML::LoadFile(dir_ + "/calib/stereo_right.yaml");
  EXPECT_EQ(right["camera_name"].as<std::string>(), "right");
  EXPECT_EQ(right["image_width"].as<int>(), 720);
  const double fx_rect = right["projection_matrix"]["data"][0].as<double>();
  EXPECT_NEAR(right["projection_matrix"]["data"][3].as<double>(), -fx_rect * 0.005, fx_rect * 5e-5);
  const YAML::Node left = YAML::LoadFile(dir_ + "/calib/stereo_left.yaml");
  EXPECT_NEAR(left["camera_matrix"]["data"][0].as<double>(), 835.2, 835.2 * 0.005);
}

TEST_F(CalibrateCli, BadInputGivesOneClearErrorLine) {
  ChildProcess no_match({ENDOSCAN_EXE, "calibrate", "stereo", "--left", dir_ + "/left*.png",
                         "--right", dir_ + "/right*.png", "--square-mm", "3"});
  EXPECT_EQ(no_match.wait(30.0), 2) << no_match.output();
  EXPECT_NE(no_match.output().find("error: --left '" + dir_ + "/left*.png': no file matches"),
            std::string::npos)
      << no_match.output();

  const std::string data = "/usr/share/doc/opencv-doc/examples/data";
  ChildProcess square({ENDOSCAN_EXE, "calibrate", "stereo", "--left", data + "/left0*.jpg",
                       "--right", data + "/right0*.jpg", "--square-mm", "0", "--out",
                       dir_ + "/s.yaml"});
  EXPECT_EQ(square.wait(30.0), 2) << square.output();
  EXPECT_NE(square.output().find("error: square_mm: must be positive"), std::string::npos)
      << square.output();
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/s.yaml"));

  ChildProcess board({ENDOSCAN_EXE, "calibrate", "stereo", "--left", data + "/left0*.jpg",
                      "--right", data + "/right0*.jpg", "--board", "nine", "--square-mm", "25"});
  EXPECT_EQ(board.wait(30.0), 2) << board.output();
  EXPECT_NE(board.output().find("error: --board 'nine'"), std::string::npos) << board.output();
}

}  // namespace
