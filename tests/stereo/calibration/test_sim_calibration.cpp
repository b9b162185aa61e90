// Calibration against ground truth: a simulator-rendered chessboard set of the default stereo
// laparoscope (true K, D and baseline known), outlier flagging and rectification.
#include "endoscan/sim/calibration_board.hpp"
#include "sim_calibration.hpp"
#include "endoscan/stereo/stereo_calibrator.hpp"
#include "endoscan/stereo/stereo_rectifier.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace {

using endoscan::stereo::StereoCalibration;
using endoscan::stereo::StereoCalibrationOptions;
using endoscan::stereo::StereoCalibrationReport;
namespace sim = endoscan::sim;

constexpr int kViews = 15;

/// One rendered set shared by the tests of this file and, since ctest runs each test in its
/// own process and rendering dominates in sanitizer builds, by every process of this build:
/// it is rendered once into a folder named after the test executable's modification time
/// (a rebuild renders afresh) and published by an atomic rename, so parallel runs agree.
class SimCalibrationSet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto built = std::filesystem::last_write_time("/proc/self/exe").time_since_epoch().count();
    const std::filesystem::path tmp = std::filesystem::temp_directory_path();
    dir_ = new std::string((tmp / ("endoscan_calib_sim_set_" + std::to_string(built))).string());
    if (std::filesystem::exists(*dir_ + "/truth.yaml")) return;
    const std::string staging = *dir_ + ".staging" + std::to_string(getpid());
    sim::CalibrationSetOptions set;
    set.out_dir = staging;
    set.poses.views = kViews;
    sim::write_calibration_set(set);
    std::error_code error;
    std::filesystem::rename(staging, *dir_, error);
    if (error) std::filesystem::remove_all(staging);  // another process published it first
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static std::string file(const char* prefix, int index) {
    char name[32];
    std::snprintf(name, sizeof(name), "%s%02d.png", prefix, index);
    return *dir_ + "/" + name;
  }
  static StereoCalibrationOptions options() {
    StereoCalibrationOptions options;
    for (int i = 1; i <= kViews; ++i) {
      options.left_files.push_back(file("left", i));
      options.right_files.push_back(file("right", i));
    }
    options.square_mm = sim::ChessboardConfig{}.square_mm;
    return options;
  }
  static void calibrate(const StereoCalibrationOptions& options, StereoCalibration* result,
                        StereoCalibrationReport* report) {
    const auto status = endoscan::stereo::calibrate_stereo(options, result, report);
    ASSERT_TRUE(status) << status.message();
  }

  static std::string* dir_;
};
std::string* SimCalibrationSet::dir_ = nullptr;

void expect_intrinsics(const endoscan::stereo::CameraCalibration& got,
                       const sim::CameraModelConfig& truth, const char* which) {
  std::printf("  %s: fx %.3f (%.3f) fy %.3f (%.3f) cx %.3f (%.3f) cy %.3f (%.3f) k1 %.4f (%.4f) "
              "k2 %.4f (%.4f)\n",
              which, got.K(0, 0), truth.fx_px, got.K(1, 1), truth.fy_px, got.K(0, 2), truth.cx_px,
              got.K(1, 2), truth.cy_px, got.D[0], truth.k1, got.D[1], truth.k2);
  EXPECT_NEAR(got.K(0, 0), truth.fx_px, 0.005 * truth.fx_px) << which;
  EXPECT_NEAR(got.K(1, 1), truth.fy_px, 0.005 * truth.fy_px) << which;
  EXPECT_NEAR(got.K(0, 2), truth.cx_px, 2.0) << which;
  EXPECT_NEAR(got.K(1, 2), truth.cy_px, 2.0) << which;
  EXPECT_NEAR(got.D[0], truth.k1, 0.02) << which;
}

TEST_F(SimCalibrationSet, RecoversTheTrueIntrinsicsAndBaseline) {
  StereoCalibration result;
  StereoCalibrationReport report;
  calibrate(options(), &result, &report);
  std::printf("  rms left %.4f right %.4f stereo %.4f px, %d of %d views\n", report.rms_left_px,
              report.rms_right_px, report.rms_stereo_px, report.views_used, kViews);
  EXPECT_EQ(report.views_used, kViews);  // nothing is wrong with any view
  EXPECT_LT(report.rms_stereo_px, 0.2);
  const sim::StereoCameraConfig truth;
  expect_intrinsics(result.left, truth.left, "left");
  expect_intrinsics(result.right, truth.right, "right");
  const double baseline_m = cv::norm(result.T_right_left_m);
  std::printf("  baseline %.6f m (%.6f), T = (%.6f, %.6f, %.6f)\n", baseline_m, truth.baseline_m,
              result.T_right_left_m[0], result.T_right_left_m[1], result.T_right_left_m[2]);
  EXPECT_NEAR(baseline_m, truth.baseline_m, 0.01 * truth.baseline_m);
  EXPECT_NEAR(result.T_right_left_m[0], -truth.baseline_m, 0.01 * truth.baseline_m);
}

TEST_F(SimCalibrationSet, TruthFileHoldsTheTrueCameras) {
  std::ifstream truth(*dir_ + "/truth.yaml");
  std::stringstream text;
  text << truth.rdbuf();
  EXPECT_NE(text.str().find("baseline_m: 0.005"), std::string::npos) << text.str().substr(0, 400);
  EXPECT_NE(text.str().find("fx_px: 835.2"), std::string::npos);
  EXPECT_NE(text.str().find("fx_px: 832.7"), std::string::npos);
  EXPECT_NE(text.str().find("T_left_board"), std::string::npos);
}

TEST_F(SimCalibrationSet, FlagsAViewWhoseCornersWereMoved) {
  const StereoCalibrationOptions opts = options();
  cv::Size size;
  std::vector<endoscan::stereo::ViewCorners> views;
  ASSERT_TRUE(endoscan::stereo::detect_corners(opts, &size, &views));
  ASSERT_EQ(views.size(), static_cast<std::size_t>(kViews));
  // A detector gone wrong in one view: every corner of the right image pushed ~1.5 px at random.
  cv::RNG rng(3);
  for (auto& corner : views[6].right) {
    corner += cv::Point2f(static_cast<float>(rng.gaussian(1.5)), static_cast<float>(rng.gaussian(1.5)));
  }
  StereoCalibration result;
  StereoCalibrationReport report;
  const auto status = endoscan::stereo::calibrate_from_corners(opts, size, views, &result, &report);
  ASSERT_TRUE(status) << status.message();
  for (int i = 0; i < kViews; ++i) {
    EXPECT_EQ(report.views[static_cast<std::size_t>(i)].outlier, i == 6) << "view " << i + 1;
  }
  EXPECT_GT(report.views[6].rms_right_px, 1.0);
  EXPECT_EQ(report.views_used, kViews - 1);
  EXPECT_LT(report.rms_stereo_px, 0.2);  // calibrated again without it
}

TEST_F(SimCalibrationSet, FlagsAViewRenderedByADifferentCamera) {
  // View 4's left image swapped for one taken by another lens (stronger barrel distortion,
  // 3% longer focal length), as when images of two scopes get mixed up.
  sim::StereoCameraConfig other;
  other.left.fx_px *= 1.03;
  other.left.fy_px *= 1.03;
  other.left.k1 = -0.30;
  const sim::StereoCamera camera = sim::make_stereo_camera(other);
  const std::vector<Eigen::Isometry3d> poses =
      sim::make_calibration_poses(sim::make_stereo_camera(), sim::ChessboardConfig{}, {});
  const sim::ChessboardRenderer renderer(camera.left, sim::ChessboardConfig{});
  const std::string wrong = (std::filesystem::temp_directory_path() /
                             ("calib_wrong_left04_" + std::to_string(getpid()) + ".png"))
                                .string();
  ASSERT_TRUE(cv::imwrite(wrong, renderer.render_bgr(poses[3], 99)));
  StereoCalibrationOptions opts = options();
  opts.left_files[3] = wrong;
  StereoCalibration result;
  StereoCalibrationReport report;
  calibrate(opts, &result, &report);
  for (int i = 0; i < kViews; ++i) {
    EXPECT_EQ(report.views[static_cast<std::size_t>(i)].outlier, i == 3)
        << "view " << i + 1 << " rms " << report.views[static_cast<std::size_t>(i)].rms_left_px;
  }
  std::printf("  wrong-camera view rms left %.3f px\n", report.views[3].rms_left_px);
  std::filesystem::remove(wrong);
  EXPECT_EQ(report.views_used, kViews - 1);
  EXPECT_NEAR(result.left.K(0, 0), sim::StereoCameraConfig{}.left.fx_px, 0.005 * 835.2);
}

/// Row difference of matching chessboard corners in a rectified pair (max over the corners).
double max_row_difference_px(const cv::Mat& left, const cv::Mat& right, int* corners_compared) {
  cv::Mat left_gray, right_gray;
  cv::cvtColor(left, left_gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(right, right_gray, cv::COLOR_BGR2GRAY);
  const cv::Size board(9, 6);
  const std::vector<cv::Point2f> l = endoscan::stereo::find_chessboard_corners(left_gray, board);
  std::vector<cv::Point2f> r = endoscan::stereo::find_chessboard_corners(right_gray, board);
  if (l.empty() || r.empty()) return -1.0;
  if ((l.back() - l.front()).dot(r.back() - r.front()) < 0.0F) std::reverse(r.begin(), r.end());
  double worst_px = 0.0;
  for (std::size_t i = 0; i < l.size(); ++i) {
    worst_px = std::max(worst_px, static_cast<double>(std::abs(l[i].y - r[i].y)));
  }
  *corners_compared += static_cast<int>(l.size());
  return worst_px;
}

double worst_row_difference_px(const endoscan::stereo::StereoRectifier& rectifier,
                               const StereoCalibrationOptions& opts, int* corners_compared) {
  double worst_px = 0.0;
  for (std::size_t i = 0; i < opts.left_files.size(); ++i) {
    cv::Mat left_rect, right_rect;
    const auto status = rectifier.rectify(cv::imread(opts.left_files[i]),
                                          cv::imread(opts.right_files[i]), &left_rect, &right_rect);
    EXPECT_TRUE(status) << status.message();
    const double dv_px = max_row_difference_px(left_rect, right_rect, corners_compared);
    EXPECT_GE(dv_px, 0.0) << "board not found after rectification in pair " << i + 1;
    worst_px = std::max(worst_px, dv_px);
  }
  return worst_px;
}

TEST_F(SimCalibrationSet, RectifiedCornersLieOnTheSameRows) {
  StereoCalibration result;
  StereoCalibrationReport report;
  calibrate(options(), &result, &report);
  endoscan::stereo::StereoRectifier rectifier;
  ASSERT_TRUE(rectifier.init(result));
  int corners = 0;
  const double worst_px = worst_row_difference_px(rectifier, options(), &corners);
  std::printf("  calibrated: worst |dv| %.3f px over %d corners, f' %.2f px, baseline %.6f m\n",
              worst_px, corners, rectifier.focal_px(), rectifier.baseline_m());
  EXPECT_EQ(corners, kViews * 54);
  EXPECT_LT(worst_px, 0.3);
  EXPECT_NEAR(rectifier.baseline_m(), 0.005, 0.00005);
  EXPECT_NEAR(rectifier.Q()(3, 2), 1.0 / rectifier.baseline_m(), 1e-9);
}

TEST_F(SimCalibrationSet, RectifierAcceptsTheSimulatorsCameraInfo) {
  // The simulator publishes ideal R and P; the same rectifier must align its rows too.
  const sim::StereoCamera camera = sim::make_stereo_camera();
  const StereoCalibration truth = sim::exact_calibration(camera);
  endoscan::stereo::StereoRectifier rectifier;
  ASSERT_TRUE(rectifier.init(truth));
  int corners = 0;
  const double worst_px = worst_row_difference_px(rectifier, options(), &corners);
  std::printf("  sim camera_info: worst |dv| %.3f px\n", worst_px);
  EXPECT_LT(worst_px, 0.3);
  // Compare Q with what cv::stereoRectify would give for this geometry's P matrices.
  EXPECT_DOUBLE_EQ(rectifier.focal_px(), camera.left_info.p[0]);
  EXPECT_NEAR(rectifier.baseline_m(), 0.005, 1e-12);
}

TEST(StereoRectifier, RejectsWrongImagesAndBadProjections) {
  const sim::StereoCamera camera = sim::make_stereo_camera();
  StereoCalibration truth;
  endoscan::stereo::CameraInfoArrays left, right;
  left.width_px = right.width_px = 720;
  left.height_px = right.height_px = 576;
  left.d = camera.left_info.d;
  right.d = camera.right_info.d;
  left.k = camera.left_info.k;
  right.k = camera.right_info.k;
  left.r = right.r = camera.left_info.r;
  left.p = camera.left_info.p;
  right.p = camera.right_info.p;
  truth.left = endoscan::stereo::from_camera_info_arrays(left, "left");
  truth.right = endoscan::stereo::from_camera_info_arrays(right, "right");
  endoscan::stereo::StereoRectifier rectifier;
  cv::Mat a, b;
  EXPECT_FALSE(rectifier.rectify(cv::Mat(576, 720, CV_8UC3), cv::Mat(576, 720, CV_8UC3), &a, &b));
  ASSERT_TRUE(rectifier.init(truth));
  const auto wrong_size = rectifier.rectify(cv::Mat(576, 720, CV_8UC3), cv::Mat(480, 640, CV_8UC3), &a, &b);
  EXPECT_EQ(wrong_size.message(), "right image is 640x480, the calibration is for 720x576");
  EXPECT_FALSE(rectifier.rectify(cv::Mat(), cv::Mat(576, 720, CV_8UC3), &a, &b));
  StereoCalibration no_baseline = truth;
  no_baseline.right.P(0, 3) = 0.0;
  EXPECT_NE(endoscan::stereo::StereoRectifier().init(no_baseline).message().find("Tx"),
            std::string::npos);
  StereoCalibration sizes = truth;
  sizes.right.width_px = 640;
  EXPECT_EQ(endoscan::stereo::StereoRectifier().init(sizes).message(),
            "left and right image sizes differ");
}

TEST(ChessboardRenderer, CornersAppearWhereTheCameraModelProjectsThem) {
  // The renderer's own ray casting against CameraModel::project(): detected corners of a
  // rendered board must sit on the exact projections of the board's corners.
  const sim::StereoCamera camera = sim::make_stereo_camera();
  const sim::ChessboardConfig board;
  const auto poses = sim::make_calibration_poses(camera, board, {});
  const sim::ChessboardRenderer renderer(camera.left, board);
  double sum_sq_px = 0.0;
  int count = 0;
  for (std::size_t v = 0; v < 4; ++v) {
    const std::vector<cv::Point2f> found =
        endoscan::stereo::find_chessboard_corners(renderer.render_gray(poses[v], 5), cv::Size(9, 6));
    ASSERT_EQ(found.size(), 54U) << "view " << v;
    const auto corners = sim::chessboard_corners_m(board);
    for (std::size_t i = 0; i < corners.size(); ++i) {
      const auto truth = camera.left.project(poses[v] * corners[i]);
      ASSERT_TRUE(truth.has_value());
      const double du = found[i].x - truth->x();
      const double dv = found[i].y - truth->y();
      sum_sq_px += du * du + dv * dv;
      ++count;
    }
  }
  const double rms_px = std::sqrt(sum_sq_px / count);
  std::printf("  detected vs projected corners: rms %.4f px over %d\n", rms_px, count);
  EXPECT_LT(rms_px, 0.1);
}

}  // namespace
