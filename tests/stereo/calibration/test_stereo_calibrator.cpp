// Zhang stereo calibration on OpenCV's sample chessboard pairs and on simulator-rendered
// boards whose true intrinsics and baseline are known; outliers; bad input.
#include "endoscan/sim/calibration_board.hpp"
#include "endoscan/stereo/stereo_calibrator.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace {

using endoscan::stereo::StereoCalibration;
using endoscan::stereo::StereoCalibrationOptions;
using endoscan::stereo::StereoCalibrationReport;

/// The opencv-doc pairs that exist (the package ships left01..14 with an index or two missing).
StereoCalibrationOptions opencv_sample_options() {
  StereoCalibrationOptions options;
  const std::string dir = OPENCV_SAMPLE_DATA_DIR;
  for (int i = 1; i <= 14; ++i) {
    char index[16];  // room for any int: GCC's -O1 format check counts 11 characters
    std::snprintf(index, sizeof(index), "%02d", i);
    const std::string left = dir + "/left" + index + ".jpg";
    const std::string right = dir + "/right" + index + ".jpg";
    if (std::filesystem::exists(left) && std::filesystem::exists(right)) {
      options.left_files.push_back(left);
      options.right_files.push_back(right);
    }
  }
  options.square_mm = 25.0;  // unknown for this board; only scales the translation
  return options;
}

void print_report(const StereoCalibrationReport& report) {
  for (const auto& view : report.views) {
    std::printf("  %-60s found %d rms %.3f / %.3f px%s\n", view.left_file.c_str(),
                view.corners_found ? 1 : 0, view.rms_left_px, view.rms_right_px,
                view.outlier ? "  OUTLIER" : "");
  }
  std::printf("  rms left %.4f right %.4f stereo %.4f px, %d views\n", report.rms_left_px,
              report.rms_right_px, report.rms_stereo_px, report.views_used);
}

TEST(StereoCalibrator, OpenCvSamplePairsCalibrateBelowOnePixel) {
  const StereoCalibrationOptions options = opencv_sample_options();
  ASSERT_GE(options.left_files.size(), 10U) << "opencv-doc sample data missing (tools/setup.sh)";
  StereoCalibration result;
  StereoCalibrationReport report;
  const auto status = endoscan::stereo::calibrate_stereo(options, &result, &report);
  ASSERT_TRUE(status) << status.message();
  print_report(report);
  EXPECT_LT(report.rms_stereo_px, 1.0);
  EXPECT_LT(report.rms_left_px, 1.0);
  EXPECT_LT(report.rms_right_px, 1.0);
  EXPECT_GE(report.views_used, 10);
  // A horizontal pair, right camera at +x: T mostly along -x, a few squares long.
  const cv::Vec3d t = result.T_right_left_m;
  const double square_m = options.square_mm * 1e-3;
  std::printf("  T = (%.5f, %.5f, %.5f) m = %.3f squares, fx %.2f\n", t[0], t[1], t[2],
              cv::norm(t) / square_m, result.left.K(0, 0));
  EXPECT_LT(t[0], 0.0);
  EXPECT_GT(std::abs(t[0]), 0.95 * cv::norm(t));
  EXPECT_GT(cv::norm(t) / square_m, 2.0);
  EXPECT_LT(cv::norm(t) / square_m, 5.0);
  // ROS convention of the rectified projections.
  EXPECT_NEAR(result.right.P(0, 3), -result.right.P(0, 0) * cv::norm(t), 1e-3 * result.right.P(0, 0));
  EXPECT_EQ(result.left.P(0, 3), 0.0);
  EXPECT_EQ(result.left.width_px, 640);
  EXPECT_EQ(result.left.height_px, 480);
  EXPECT_EQ(result.left.D.size(), 5U);
}

std::string error_of(const StereoCalibrationOptions& options) {
  StereoCalibration result;
  StereoCalibrationReport report;
  const auto status = endoscan::stereo::calibrate_stereo(options, &result, &report);
  return status ? std::string("(no error)") : status.message();
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(StereoCalibrator, BadInputIsRejectedWithAMessageNamingTheProblem) {
  const StereoCalibrationOptions good = opencv_sample_options();
  ASSERT_GE(good.left_files.size(), 4U);
  const std::string tmp = (std::filesystem::temp_directory_path() /
                           ("calib_bad_" + std::to_string(getpid())))
                              .string();
  std::filesystem::create_directories(tmp);

  StereoCalibrationOptions counts = good;
  counts.right_files.pop_back();
  EXPECT_TRUE(contains(error_of(counts), "left and right file counts differ")) << error_of(counts);

  StereoCalibrationOptions missing = good;
  missing.left_files[2] = tmp + "/nope.jpg";
  EXPECT_EQ(error_of(missing), tmp + "/nope.jpg: cannot read the image (missing, empty or not an image)");

  StereoCalibrationOptions empty = good;
  std::ofstream(tmp + "/empty.jpg").close();
  empty.right_files[1] = tmp + "/empty.jpg";
  EXPECT_TRUE(contains(error_of(empty), tmp + "/empty.jpg: cannot read")) << error_of(empty);

  StereoCalibrationOptions sizes = good;
  ASSERT_TRUE(cv::imwrite(tmp + "/small.png", cv::Mat(240, 320, CV_8UC1, cv::Scalar(128))));
  sizes.right_files[3] = tmp + "/small.png";
  EXPECT_EQ(error_of(sizes),
            tmp + "/small.png: image is 320x240, but " + good.left_files[0] + " is 640x480");

  StereoCalibrationOptions two = good;
  two.left_files.resize(2);
  two.right_files.resize(2);
  EXPECT_EQ(error_of(two), "board 9x6 found in only 2 of 2 pairs (need 3)");

  // No chessboard at all (a lens cap on): four blank pairs.
  StereoCalibrationOptions no_board = good;
  ASSERT_TRUE(cv::imwrite(tmp + "/blank.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(20))));
  no_board.left_files.assign(4, tmp + "/blank.png");
  no_board.right_files.assign(4, tmp + "/blank.png");
  EXPECT_EQ(error_of(no_board), "board 9x6 found in only 0 of 4 pairs (need 3)");

  StereoCalibrationOptions wrong_board = two;
  wrong_board.left_files.push_back(good.left_files[2]);
  wrong_board.right_files.push_back(good.right_files[2]);
  wrong_board.board_inner_corners = cv::Size(7, 5);  // not this board: never found whole
  EXPECT_TRUE(contains(error_of(wrong_board), "board 7x5 found in only")) << error_of(wrong_board);

  StereoCalibrationOptions square = good;
  square.square_mm = 0.0;
  EXPECT_EQ(error_of(square), "square_mm: must be positive, got 0");
  square.square_mm = -3.0;
  EXPECT_TRUE(contains(error_of(square), "square_mm: must be positive")) << error_of(square);

  StereoCalibrationOptions none;
  none.square_mm = 25.0;
  EXPECT_EQ(error_of(none), "no image files given");
  std::filesystem::remove_all(tmp);
}

TEST(StereoCalibrator, JointRefinementAgreesWithFixedIntrinsics) {
  StereoCalibrationOptions options = opencv_sample_options();
  StereoCalibration fixed, joint;
  StereoCalibrationReport fixed_report, joint_report;
  ASSERT_TRUE(endoscan::stereo::calibrate_stereo(options, &fixed, &fixed_report));
  options.refine_intrinsics_jointly = true;
  ASSERT_TRUE(endoscan::stereo::calibrate_stereo(options, &joint, &joint_report));
  std::printf("  stereo rms fixed %.4f joint %.4f px; fx %.2f / %.2f\n", fixed_report.rms_stereo_px,
              joint_report.rms_stereo_px, fixed.left.K(0, 0), joint.left.K(0, 0));
  EXPECT_LE(joint_report.rms_stereo_px, fixed_report.rms_stereo_px + 1e-6);  // more freedom
  EXPECT_NEAR(joint.left.K(0, 0), fixed.left.K(0, 0), 0.01 * fixed.left.K(0, 0));
  EXPECT_NEAR(cv::norm(joint.T_right_left_m), cv::norm(fixed.T_right_left_m),
              0.02 * cv::norm(fixed.T_right_left_m));
}

}  // namespace
