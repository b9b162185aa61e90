// camera_calibration YAML files: round trips, a hand-written ROS file, and errors that name
// the file and the key.
#include "endoscan/stereo/camera_calibration_yaml.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace {

using endoscan::stereo::CameraCalibration;
using endoscan::stereo::StereoCalibration;

class TempDir {
 public:
  TempDir() : path_(std::filesystem::temp_directory_path() /
                    ("calib_yaml_" + std::to_string(getpid()) + "_" + std::to_string(counter_++))) {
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

CameraCalibration sample_camera(double fx, const std::string& name) {
  CameraCalibration c;
  c.camera_name = name;
  c.width_px = 720;
  c.height_px = 576;
  c.K = cv::Matx33d(fx, 0.0, 364.8123456789, 0.0, fx * 1.004, 285.3, 0.0, 0.0, 1.0);
  c.D = {-0.105, 0.062, 0.0008, -0.0005, 1.0 / 3.0};
  c.R = cv::Matx33d(0.9999, -0.01, 0.001, 0.01, 0.9999, 0.002, -0.001, -0.002, 1.0);
  c.P = cv::Matx34d(fx, 0.0, 350.1, -fx * 0.005, 0.0, fx, 290.2, 0.0, 0.0, 0.0, 1.0, 0.0);
  return c;
}

void expect_equal(const CameraCalibration& a, const CameraCalibration& b) {
  EXPECT_EQ(a.camera_name, b.camera_name);
  EXPECT_EQ(a.width_px, b.width_px);
  EXPECT_EQ(a.height_px, b.height_px);
  EXPECT_EQ(a.distortion_model, b.distortion_model);
  EXPECT_EQ(a.D, b.D);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(a.K.val[i], b.K.val[i]) << "K[" << i << "]";
  for (int i = 0; i < 9; ++i) EXPECT_EQ(a.R.val[i], b.R.val[i]) << "R[" << i << "]";
  for (int i = 0; i < 12; ++i) EXPECT_EQ(a.P.val[i], b.P.val[i]) << "P[" << i << "]";
}

TEST(CameraCalibrationYaml, CameraFileRoundTripsExactly) {
  const TempDir dir;
  const CameraCalibration written = sample_camera(835.2, "stereo left");
  ASSERT_TRUE(endoscan::stereo::write_camera_calibration(dir.file("left.yaml"), written));
  CameraCalibration read;
  const auto status = endoscan::stereo::read_camera_calibration(dir.file("left.yaml"), &read);
  ASSERT_TRUE(status) << status.message();
  expect_equal(written, read);
}

TEST(CameraCalibrationYaml, StereoFileRoundTripsAndWritesPerCameraFiles) {
  const TempDir dir;
  StereoCalibration written;
  written.left = sample_camera(835.2, "left");
  written.right = sample_camera(832.7, "right");
  written.R_right_left = cv::Matx33d(1.0, 0.001, 0.0, -0.001, 1.0, 0.0, 0.0, 0.0, 1.0);
  written.T_right_left_m = cv::Vec3d(-0.005, 1e-5, -2e-6);
  written.rms_px = 0.4123;
  const std::string path = dir.file("calib/stereo.yaml");  // the folder does not exist yet
  ASSERT_TRUE(endoscan::stereo::write_stereo_calibration(path, written));
  StereoCalibration read;
  const auto status = endoscan::stereo::read_stereo_calibration(path, &read);
  ASSERT_TRUE(status) << status.message();
  expect_equal(written.left, read.left);
  expect_equal(written.right, read.right);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(written.R_right_left.val[i], read.R_right_left.val[i]);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(written.T_right_left_m[i], read.T_right_left_m[i]);
  EXPECT_EQ(written.rms_px, read.rms_px);

  EXPECT_EQ(endoscan::stereo::left_camera_file(path), dir.file("calib/stereo_left.yaml"));
  CameraCalibration right;
  ASSERT_TRUE(endoscan::stereo::read_camera_calibration(dir.file("calib/stereo_right.yaml"), &right));
  expect_equal(written.right, right);
  CameraCalibration left;
  ASSERT_TRUE(endoscan::stereo::read_camera_calibration(dir.file("calib/stereo_left.yaml"), &left));
  expect_equal(written.left, left);
}

// As camera_calibration's cameracalibrator writes it (ROS Noetic / Humble, ost.yaml).
constexpr const char* kRosFile = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo/left
camera_matrix:
  rows: 3
  cols: 3
  data: [ 536.07343,    0.     ,  342.37047,
            0.     ,  536.01634,  235.53685,
            0.     ,    0.     ,    1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.265088, -0.046597, 0.001833, -0.000315, 0.252338]
rectification_matrix:
  rows: 3
  cols: 3
  data: [ 0.99998, 0.00347, -0.00469,
         -0.00347, 0.99999,  0.00072,
          0.00469, -0.00071, 0.99998]
projection_matrix:
  rows: 3
  cols: 4
  data: [ 474.0,   0. , 333.2, 0. ,
            0. , 474.0, 240.1, 0. ,
            0. ,   0. ,   1. , 0. ]
)";

TEST(CameraCalibrationYaml, ParsesAHandWrittenRosFile) {
  const TempDir dir;
  CameraCalibration read;
  const auto status = endoscan::stereo::read_camera_calibration(dir.write("ost.yaml", kRosFile), &read);
  ASSERT_TRUE(status) << status.message();
  EXPECT_EQ(read.camera_name, "narrow_stereo/left");
  EXPECT_EQ(read.width_px, 640);
  EXPECT_EQ(read.height_px, 480);
  EXPECT_DOUBLE_EQ(read.K(0, 0), 536.07343);
  EXPECT_DOUBLE_EQ(read.K(1, 2), 235.53685);
  ASSERT_EQ(read.D.size(), 5U);
  EXPECT_DOUBLE_EQ(read.D[4], 0.252338);
  EXPECT_DOUBLE_EQ(read.R(2, 1), -0.00071);
  EXPECT_DOUBLE_EQ(read.P(1, 2), 240.1);
}

std::string error_of(const TempDir& dir, const std::string& text) {
  CameraCalibration read;
  const auto status = endoscan::stereo::read_camera_calibration(dir.write("bad.yaml", text), &read);
  return status ? std::string("(no error)") : status.message();
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

TEST(CameraCalibrationYaml, ErrorsNameTheFileAndTheKey) {
  const TempDir dir;
  const std::string base(kRosFile);
  EXPECT_EQ(error_of(dir, replace(base, "image_width: 640\n", "")),
            dir.file("bad.yaml") + ": image_width: missing");
  EXPECT_EQ(error_of(dir, replace(base, "image_height: 480", "image_height: tall")),
            dir.file("bad.yaml") + ": image_height: not an integer");
  EXPECT_NE(error_of(dir, replace(base, "projection_matrix:", "projection:"))
                .find("bad.yaml: projection_matrix: missing"),
            std::string::npos);
  EXPECT_NE(error_of(dir, replace(base, "0.252338]", "]")).find("distortion_coefficients.data: has 4"),
            std::string::npos);
  EXPECT_NE(error_of(dir, replace(base, "  rows: 3\n  cols: 4", "  rows: 3\n  cols: 3"))
                .find("projection_matrix: is 3x3, expected 3x4"),
            std::string::npos);
  EXPECT_NE(error_of(dir, replace(base, "474.0,   0. , 333.2", "474.0,   zero , 333.2"))
                .find("projection_matrix.data: not a number"),
            std::string::npos);
  EXPECT_NE(error_of(dir, "image_width: [640\n").find("bad.yaml: not valid YAML"), std::string::npos);
  CameraCalibration read;
  EXPECT_EQ(endoscan::stereo::read_camera_calibration(dir.file("none.yaml"), &read).message(),
            dir.file("none.yaml") + ": no such file");
}

TEST(CameraCalibrationYaml, StereoErrorsNameTheSection) {
  const TempDir dir;
  std::string indented;
  std::istringstream lines(kRosFile);
  for (std::string line; std::getline(lines, line);) indented += "  " + line + "\n";
  const std::string left = "left:\n" + indented;
  StereoCalibration read;
  const auto no_right = endoscan::stereo::read_stereo_calibration(dir.write("s.yaml", left), &read);
  EXPECT_EQ(no_right.message(), dir.file("s.yaml") + ": right: missing or not a map");
  const std::string both = left + "right:\n" + replace(indented, "  camera_matrix:", "  camera_matrx:");
  const auto bad_key = endoscan::stereo::read_stereo_calibration(dir.write("s.yaml", both), &read);
  EXPECT_NE(bad_key.message().find("s.yaml: right.camera_matrix: missing"), std::string::npos)
      << bad_key.message();
  const std::string no_translation = left + "right:\n" + indented +
                                     "stereo:\n  rotation: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, "
                                     "0, 0, 0, 1]}\n  rms_px: 0.3\n";
  const auto no_t = endoscan::stereo::read_stereo_calibration(dir.write("s.yaml", no_translation), &read);
  EXPECT_NE(no_t.message().find("s.yaml: stereo.translation_m: missing"), std::string::npos)
      << no_t.message();
}

TEST(CameraCalibrationYaml, CameraInfoArraysRoundTrip) {
  const CameraCalibration c = sample_camera(835.2, "left");
  const auto info = endoscan::stereo::to_camera_info_arrays(c);
  EXPECT_EQ(info.k[2], c.K(0, 2));
  EXPECT_EQ(info.p[3], c.P(0, 3));
  expect_equal(c, endoscan::stereo::from_camera_info_arrays(info, "left"));
}

}  // namespace
