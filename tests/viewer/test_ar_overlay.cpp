// The AR overlay's geometry: the pCLE frame lands on the projection of the plane's square, its
// centre on the projected origin and its corners on the projected corners, tilted or not; the
// camera image outside is untouched; a plane behind the camera is refused.
#include "endoscan/viewer/ar_overlay.hpp"

#include <gtest/gtest.h>

namespace {

using endoscan::viewer::OverlayOptions;
using endoscan::viewer::overlay_on_plane;

Eigen::Matrix3d camera_k() {
  Eigen::Matrix3d K;
  K << 800.0, 0.0, 640.0, 0.0, 800.0, 360.0, 0.0, 0.0, 1.0;
  return K;
}

TEST(ArOverlay, AFacingPlaneAt60MmCoversItsProjectedSquare) {
  cv::Mat image(720, 1280, CV_8UC3, cv::Scalar(0, 0, 100));
  const cv::Mat frame(300, 300, CV_8UC1, cv::Scalar(200));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.0, 0.0, 0.06);
  OverlayOptions options;
  options.opacity = 1.0;
  options.disc = false;
  ASSERT_TRUE(overlay_on_plane(frame, camera_k(), T, options, &image));
  // 6 mm at 60 mm through f = 800 px: 80 px, centred on the principal point.
  EXPECT_EQ(image.at<cv::Vec3b>(360, 640), cv::Vec3b(200, 200, 200));
  EXPECT_EQ(image.at<cv::Vec3b>(360 - 38, 640 - 38), cv::Vec3b(200, 200, 200));
  EXPECT_EQ(image.at<cv::Vec3b>(360 - 43, 640), cv::Vec3b(0, 0, 100));
  EXPECT_EQ(image.at<cv::Vec3b>(360, 640 + 43), cv::Vec3b(0, 0, 100));
}

TEST(ArOverlay, ATiltedPlaneKeepsItsCentreAndTheDiscShowsOnly) {
  cv::Mat image(720, 1280, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat frame(300, 300, CV_8UC1, cv::Scalar(255));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.01, -0.005, 0.07);
  ASSERT_TRUE(overlay_on_plane(frame, camera_k(), T, OverlayOptions{}, &image));
  const Eigen::Vector3d c = camera_k() * (T.translation() / T.translation().z());
  EXPECT_GT(image.at<cv::Vec3b>(static_cast<int>(c.y()), static_cast<int>(c.x()))[0], 200);
  // A corner of the square is outside the bundle's disc: not drawn.
  const Eigen::Vector3d corner = T * Eigen::Vector3d(-0.0029, -0.0029, 0.0);
  const Eigen::Vector3d uv = camera_k() * (corner / corner.z());
  EXPECT_EQ(image.at<cv::Vec3b>(static_cast<int>(uv.y()), static_cast<int>(uv.x())), cv::Vec3b(0, 0, 0));
}

TEST(ArOverlay, APlaneBehindTheCameraOrBadImagesAreRefused) {
  cv::Mat image(720, 1280, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat before = image.clone();
  const cv::Mat frame(300, 300, CV_8UC1, cv::Scalar(255));
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation() = Eigen::Vector3d(0.0, 0.0, -0.05);
  EXPECT_FALSE(overlay_on_plane(frame, camera_k(), behind, OverlayOptions{}, &image));
  EXPECT_EQ(cv::norm(image, before, cv::NORM_INF), 0.0);
  Eigen::Isometry3d ahead = Eigen::Isometry3d::Identity();
  ahead.translation() = Eigen::Vector3d(0.0, 0.0, 0.05);
  cv::Mat grey(720, 1280, CV_8UC1);
  EXPECT_FALSE(overlay_on_plane(frame, camera_k(), ahead, OverlayOptions{}, &grey));
  EXPECT_FALSE(overlay_on_plane(cv::Mat(), camera_k(), ahead, OverlayOptions{}, &image));
}

}  // namespace
