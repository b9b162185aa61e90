// The config/calib/ files: round trips, a hand-written file in the documented format, and every
// kind of bad file rejected with the file and the key named.
#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/marker/pose_errors.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using endoscan::marker::HandEyeCalibration;
using endoscan::marker::ProbeTipCalibration;

class TempDir {
 public:
  TempDir()
      : path_(
            std::filesystem::temp_directory_path() /
            ("marker_calib_yaml_" + std::to_string(getpid()) + "_" + std::to_string(counter_++))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

Eigen::Isometry3d pose(double angle_rad, const Eigen::Vector3d& axis, const Eigen::Vector3d& t_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  T.translation() = t_m;
  return T;
}

HandEyeCalibration sample_hand_eye() {
  HandEyeCalibration c;
  c.result.T_ee_marker = pose(1.234567, Eigen::Vector3d(0.1, -0.7, 0.3),
                              Eigen::Vector3d(0.0123456789, -0.004, 1.0 / 3.0 * 0.1));
  c.result.T_camera_base =
      pose(2.5, Eigen::Vector3d(-0.4, 0.2, 0.9), Eigen::Vector3d(0.05, -0.0312, 0.1987654321));
  c.result.samples = 17;
  c.result.residual_trans_mm_rms = 0.2345678901;
  c.result.residual_rot_deg_rms = 1.0 / 7.0;
  c.method = "tsai";
  c.created = "2026-01-31T12:00:00Z \"quoted\" a\\b: c";
  return c;
}

ProbeTipCalibration sample_probe_tip() {
  ProbeTipCalibration c;
  c.T_marker_tip = pose(0.7, Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.001, -0.02, 0.1234));
  c.residual_mm_rms = 0.31;
  c.samples = 12;
  c.created = "2026-02-01T08:30:00Z";
  return c;
}

void expect_same_pose(const Eigen::Isometry3d& got, const Eigen::Isometry3d& want) {
  EXPECT_LT(endoscan::marker::translation_error_mm(got, want), 1e-12);
  EXPECT_LT((got.linear() - want.linear()).cwiseAbs().maxCoeff(), 1e-14);
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::string read_text(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

TEST(CalibrationYaml, HandEyeRoundTripsAndCreatesFolders) {
  const TempDir dir;
  const std::string path = dir.file("config/calib/hand_eye.yaml");
  const HandEyeCalibration written = sample_hand_eye();
  ASSERT_TRUE(write_hand_eye_calibration(path, written));
  HandEyeCalibration read;
  const auto status = read_hand_eye_calibration(path, &read);
  ASSERT_TRUE(status) << status.message();
  expect_same_pose(read.result.T_ee_marker, written.result.T_ee_marker);
  expect_same_pose(read.result.T_camera_base, written.result.T_camera_base);
  EXPECT_EQ(read.result.samples, written.result.samples);
  EXPECT_EQ(read.result.residual_trans_mm_rms, written.result.residual_trans_mm_rms);
  EXPECT_EQ(read.result.residual_rot_deg_rms, written.result.residual_rot_deg_rms);
  EXPECT_EQ(read.method, written.method);
  EXPECT_EQ(read.created, written.created);
}

TEST(CalibrationYaml, ProbeTipRoundTrips) {
  const TempDir dir;
  const std::string path = dir.file("deep/er/probe_tip.yaml");
  const ProbeTipCalibration written = sample_probe_tip();
  ASSERT_TRUE(write_probe_tip_calibration(path, written));
  ProbeTipCalibration read;
  const auto status = read_probe_tip_calibration(path, &read);
  ASSERT_TRUE(status) << status.message();
  expect_same_pose(read.T_marker_tip, written.T_marker_tip);
  EXPECT_EQ(read.samples, written.samples);
  EXPECT_EQ(read.residual_mm_rms, written.residual_mm_rms);
  EXPECT_EQ(read.method, "pivot");
  EXPECT_EQ(read.created, written.created);
}

TEST(CalibrationYaml, WrittenFileIsCommentedInTheTfLayout) {
  const TempDir dir;
  const std::string path = dir.file("hand_eye.yaml");
  ASSERT_TRUE(write_hand_eye_calibration(path, sample_hand_eye()));
  const std::string text = read_text(path);
  EXPECT_TRUE(contains(text, "# Transforms follow ROS/tf")) << text;
  EXPECT_TRUE(contains(text, "T_ee_marker: {translation_m: [")) << text;
  EXPECT_TRUE(contains(text, "], rotation_xyzw: [")) << text;
  EXPECT_TRUE(contains(text, "\nsamples: 17\n")) << text;
}

// The documented format, written by hand: quaternion [x, y, z, w], so 90 deg about z here.
TEST(CalibrationYaml, ReadsAHandWrittenFile) {
  const TempDir dir;
  const std::string path =
      dir.write("probe_tip.yaml",
                "# by hand\n"
                "T_marker_tip: {translation_m: [0.001, 0.002, 0.1],\n"
                "               rotation_xyzw: [0, 0, 0.70710678, 0.70710678]}\n"
                "samples: 9\n"
                "residual_mm_rms: 0.4\n"
                "method: pivot\n"
                "created:\n");
  ProbeTipCalibration read;
  const auto status = read_probe_tip_calibration(path, &read);
  ASSERT_TRUE(status) << status.message();
  EXPECT_TRUE((read.T_marker_tip * Eigen::Vector3d::UnitX())
                  .isApprox(Eigen::Vector3d(0.001, 1.002, 0.1), 1e-8));
  EXPECT_EQ(read.samples, 9);
  EXPECT_EQ(read.created, "");
}

TEST(CalibrationYaml, NearlyUnitQuaternionIsNormalised) {
  const TempDir dir;
  const std::string path =
      dir.write("probe_tip.yaml",
                "T_marker_tip: {translation_m: [0, 0, 0.1], rotation_xyzw: [0, 0, 0, 1.0008]}\n"
                "samples: 9\nresidual_mm_rms: 0.4\nmethod: pivot\ncreated: x\n");
  ProbeTipCalibration read;
  const auto status = read_probe_tip_calibration(path, &read);
  ASSERT_TRUE(status) << status.message();
  EXPECT_LT((read.T_marker_tip.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
}

/// One bad file: a text replacement applied to a good hand-eye file and the message part
/// expected (the file name is checked for every case).
struct BadCase {
  std::string name;
  std::string from;
  std::string to;
  std::string expected;
};

const char* const kGoodHandEye =
    "T_ee_marker: {translation_m: [0.01, 0.02, 0.03], rotation_xyzw: [0, 0, 0, 1]}\n"
    "T_camera_base: {translation_m: [0.1, 0.2, 0.3], rotation_xyzw: [1, 0, 0, 0]}\n"
    "samples: 12\n"
    "residual_trans_mm_rms: 0.2\n"
    "residual_rot_deg_rms: 0.1\n"
    "method: tsai\n"
    "created: \"2026-01-31T12:00:00Z\"\n";

std::vector<BadCase> bad_cases() {
  return {
      {"missing key", "samples: 12\n", "", "samples: missing"},
      {"missing transform", "T_camera_base:", "T_camera_bas:", "T_camera_bas: unknown key"},
      {"unknown key", "method: tsai\n", "method: tsai\nscale: 2\n", "scale: unknown key"},
      {"unknown nested key", "[0.01, 0.02, 0.03],", "[0.01, 0.02, 0.03], frame: E,",
       "T_ee_marker.frame: unknown key"},
      {"missing nested key", "rotation_xyzw: [0, 0, 0, 1]", "rot: [0, 0, 0, 1]",
       "T_ee_marker.rot: unknown key"},
      {"transform not a map",
       "T_camera_base: {translation_m: [0.1, 0.2, 0.3], rotation_xyzw: [1, 0, 0, 0]}",
       "T_camera_base: [1, 2]", "T_camera_base: must be a map"},
      {"samples not an integer", "samples: 12", "samples: twelve", "samples: not an integer"},
      {"samples fractional", "samples: 12", "samples: 12.5", "samples: not an integer"},
      {"samples negative", "samples: 12", "samples: -1", "samples: must be >= 0"},
      {"short translation", "[0.01, 0.02, 0.03]", "[0.01, 0.02]",
       "T_ee_marker.translation_m: must be a list of 3 numbers"},
      {"translation text", "[0.01, 0.02, 0.03]", "[0.01, abc, 0.03]",
       "T_ee_marker.translation_m[1]: not a number"},
      {"translation nan", "[0.1, 0.2, 0.3]", "[0.1, .nan, 0.3]",
       "T_camera_base.translation_m[1]: not finite"},
      {"quaternion inf", "[1, 0, 0, 0]", "[1, 0, 0, .inf]",
       "T_camera_base.rotation_xyzw[3]: not finite"},
      {"quaternion not unit", "[1, 0, 0, 0]", "[1, 0, 0, 0.5]",
       "T_camera_base.rotation_xyzw: not a unit quaternion"},
      {"quaternion zero", "[0, 0, 0, 1]", "[0, 0, 0, 0]",
       "T_ee_marker.rotation_xyzw: not a unit quaternion"},
      {"residual negative", "residual_rot_deg_rms: 0.1", "residual_rot_deg_rms: -0.1",
       "residual_rot_deg_rms: must be >= 0"},
      {"residual text", "residual_trans_mm_rms: 0.2", "residual_trans_mm_rms: small",
       "residual_trans_mm_rms: not a number"},
      {"method a list", "method: tsai", "method: [tsai]", "method: not a string"},
      {"not yaml", "samples: 12", "samples: [12", "not valid YAML"},
  };
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  if (at == std::string::npos) return "case text not found: " + from;
  return text.replace(at, from.size(), to);
}

TEST(CalibrationYaml, TheGoodBaseFileReads) {
  const TempDir dir;
  HandEyeCalibration read;
  const auto status = read_hand_eye_calibration(dir.write("good.yaml", kGoodHandEye), &read);
  ASSERT_TRUE(status) << status.message();
  EXPECT_EQ(read.result.samples, 12);
}

TEST(CalibrationYaml, BadFilesNameTheFileAndTheKey) {
  const TempDir dir;
  for (const BadCase& c : bad_cases()) {
    const std::string path = dir.write("bad.yaml", replaced(kGoodHandEye, c.from, c.to));
    HandEyeCalibration read;
    read.method = "untouched";
    const auto status = read_hand_eye_calibration(path, &read);
    ASSERT_FALSE(status) << c.name;
    EXPECT_TRUE(contains(status.message(), path + ": ")) << c.name << ": " << status.message();
    EXPECT_TRUE(contains(status.message(), c.expected)) << c.name << ": " << status.message();
    EXPECT_EQ(read.method, "untouched") << c.name;
  }
}

TEST(CalibrationYaml, MissingEmptyAndNonMapFilesAreRejected) {
  const TempDir dir;
  HandEyeCalibration read;
  auto status = read_hand_eye_calibration(dir.file("absent.yaml"), &read);
  EXPECT_TRUE(contains(status.message(), "absent.yaml: no such file")) << status.message();
  status = read_hand_eye_calibration(dir.write("empty.yaml", ""), &read);
  EXPECT_TRUE(contains(status.message(), "empty.yaml: top level: not a map")) << status.message();
  status = read_hand_eye_calibration(dir.write("list.yaml", "- 1\n- 2\n"), &read);
  EXPECT_TRUE(contains(status.message(), "list.yaml: top level: not a map")) << status.message();
  ProbeTipCalibration tip;
  status = read_probe_tip_calibration(dir.write("tip.yaml", kGoodHandEye), &tip);
  EXPECT_TRUE(contains(status.message(), "tip.yaml: T_ee_marker: unknown key")) << status.message();
}

TEST(CalibrationYaml, RefusesToWriteInvalidCalibrations) {
  const TempDir dir;
  HandEyeCalibration bad = sample_hand_eye();
  bad.result.T_camera_base.translation().x() = std::nan("");
  auto status = write_hand_eye_calibration(dir.file("nan.yaml"), bad);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "T_camera_base has non-finite")) << status.message();
  EXPECT_FALSE(std::filesystem::exists(dir.file("nan.yaml")));
  ProbeTipCalibration tip = sample_probe_tip();
  tip.residual_mm_rms = -1.0;
  status = write_probe_tip_calibration(dir.file("tip.yaml"), tip);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "residual_mm_rms must be finite and >= 0"))
      << status.message();
}

}  // namespace
