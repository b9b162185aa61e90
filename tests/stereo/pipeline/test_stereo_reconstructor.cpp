// StereoReconstructor on the simulated laparoscope: the surface lands on the true tissue in
// the camera frame, also when the rectified frame is rotated away from the camera's.
#include "endoscan/stereo/stereo_reconstructor.hpp"

#include "endoscan/sim/world.hpp"
#include "sim_calibration.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

namespace endoscan::stereo {
namespace {

class SimulatedPair : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::WorldConfig config;
    config.marker_file = ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml";
    world_ = new sim::World(config);
    frame_ = new sim::StereoFrame(world_->render_tissue_stereo());
  }
  static void TearDownTestSuite() {
    delete frame_;
    delete world_;
  }
  /// Median |z - z_true| (mm) of the cloud's points on their true lines of sight.
  static double median_depth_error_mm(const SurfaceCloud& cloud) {
    std::vector<double> errors;
    for (const SurfacePoint& p : cloud.points) {
      const auto pixel = world_->camera().left.project(sim::Vec3(p.x, p.y, p.z));
      if (!pixel || !world_->camera().left.in_image(*pixel)) continue;
      const float truth = frame_->left_depth_m.at<float>(static_cast<int>(std::lround(pixel->y())),
                                                          static_cast<int>(std::lround(pixel->x())));
      if (truth > 0.0F) errors.push_back(std::abs(p.z - truth) * 1e3);
    }
    if (errors.empty()) return 1e9;
    std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
    return errors[errors.size() / 2];
  }
  static ReconstructionOptions options() {
    ReconstructionOptions o;
    o.matcher.disp_max = 127;
    return o;
  }
  static sim::World* world_;
  static sim::StereoFrame* frame_;
};
sim::World* SimulatedPair::world_ = nullptr;
sim::StereoFrame* SimulatedPair::frame_ = nullptr;

TEST_F(SimulatedPair, SurfaceLiesOnTheTrueTissue) {
  StereoReconstructor reconstructor;
  ASSERT_TRUE(reconstructor.init(sim::exact_calibration(world_->camera()), options()));
  Reconstruction result;
  ASSERT_TRUE(reconstructor.reconstruct(frame_->left_bgr, frame_->right_bgr, true, &result));
  EXPECT_GT(result.cloud.points.size(), 8000U);  // the tissue fills about 40% of the view
  EXPECT_LT(median_depth_error_mm(result.cloud), 0.25);
  EXPECT_GT(result.match_ms, 0.0);
}

TEST_F(SimulatedPair, RotatedRectificationStillGivesPointsInTheCameraFrame) {
  // Both rectified cameras turned 4 degrees about the baseline (x): still a valid
  // rectification (rows stay epipolar lines), but the rectified frame is no longer the
  // camera frame.
  StereoCalibration calibration = sim::exact_calibration(world_->camera());
  cv::Matx33d turn;
  cv::Rodrigues(cv::Vec3d(4.0 * M_PI / 180.0, 0.0, 0.0), turn);
  calibration.left.R = turn * calibration.left.R;
  calibration.right.R = turn * calibration.right.R;
  StereoReconstructor reconstructor;
  ASSERT_TRUE(reconstructor.init(calibration, options()));
  Reconstruction result;
  ASSERT_TRUE(reconstructor.reconstruct(frame_->left_bgr, frame_->right_bgr, true, &result));
  ASSERT_GT(result.cloud.points.size(), 8000U);
  EXPECT_LT(median_depth_error_mm(result.cloud), 0.3);
}

TEST_F(SimulatedPair, WithoutCloudOnlyTheDisparityIsComputed) {
  StereoReconstructor reconstructor;
  Reconstruction result;
  EXPECT_FALSE(reconstructor.reconstruct(frame_->left_bgr, frame_->right_bgr, false, &result));  // before init
  ASSERT_TRUE(reconstructor.init(sim::exact_calibration(world_->camera()), options()));
  ASSERT_TRUE(reconstructor.reconstruct(frame_->left_bgr, frame_->right_bgr, false, &result));
  EXPECT_TRUE(result.cloud.points.empty());
  EXPECT_EQ(result.disparity_px.type(), CV_32FC1);
  EXPECT_GT(cv::countNonZero(result.disparity_px > 0.0F), 130000);
}

TEST_F(SimulatedPair, BadOptionsAndImagesAreErrors) {
  StereoReconstructor reconstructor;
  ReconstructionOptions o = options();
  o.matcher.disp_max = 720;
  EXPECT_NE(reconstructor.init(sim::exact_calibration(world_->camera()), o).message().find("disp_max"), std::string::npos);
  o = options();
  o.surface.stride_px = 0;
  EXPECT_NE(reconstructor.init(sim::exact_calibration(world_->camera()), o).message().find("stride_px"), std::string::npos);
  ASSERT_TRUE(reconstructor.init(sim::exact_calibration(world_->camera()), options()));
  Reconstruction result;
  EXPECT_FALSE(reconstructor.reconstruct(cv::Mat(100, 100, CV_8UC3), frame_->right_bgr, true, &result));
}

}  // namespace
}  // namespace endoscan::stereo
