// PoseEstimator on synthetic projections through the simulated laparoscope's lens: exact
// poses, the covariance against Monte Carlo, outliers, the flip ambiguity, jumps.
#include "endoscan/marker/pose_estimator.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

namespace endoscan::marker {
namespace {

const char* const kMarkerPath = ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml";
constexpr double kDeg = M_PI / 180.0;

const Marker& marker() {
  static const Marker instance = Marker::load(kMarkerPath);
  return instance;
}

/// The simulated left camera: K and plumb_bob D as its camera_info publishes them.
stereo::CameraCalibration camera() {
  stereo::CameraCalibration c;
  c.width_px = 720;
  c.height_px = 576;
  c.K = cv::Matx33d(835.2, 0.0, 364.8, 0.0, 838.6, 285.3, 0.0, 0.0, 1.0);
  c.D = {-0.105, 0.062, 0.0008, -0.0005, 0.0};
  return c;
}

/// Facing the camera `z_m` ahead, its face tilted by `tilt_rad` about x_M and rolled.
Eigen::Isometry3d view(double z_m, double tilt_rad, double roll_rad = 0.3) {
  const Eigen::Matrix3d face_on = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = face_on * Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()) *
               Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ());
  T.translation() = Eigen::Vector3d(0.004, -0.003, z_m);
  return T;
}

struct Observed {
  std::vector<int> index;
  std::vector<cv::Point2f> pixels;
};

Observed observe(const Eigen::Isometry3d& T, double noise_px, std::mt19937& random) {
  cv::Matx33d R;
  cv::eigen2cv(Eigen::Matrix3d(T.linear()), R);
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  const cv::Vec3d tvec(T.translation().x(), T.translation().y(), T.translation().z());
  std::vector<cv::Point3d> object;
  for (const MarkerDot& dot : marker().dots()) object.emplace_back(dot.x_m, dot.y_m, 0.0);
  std::vector<cv::Point2d> image;
  const stereo::CameraCalibration c = camera();
  cv::projectPoints(object, rvec, tvec, c.K, c.D, image);
  std::normal_distribution<double> noise(0.0, noise_px);
  Observed out;
  for (std::size_t j = 0; j < image.size(); ++j) {
    out.index.push_back(static_cast<int>(j));
    out.pixels.emplace_back(static_cast<float>(image[j].x + noise(random)),
                            static_cast<float>(image[j].y + noise(random)));
  }
  return out;
}

double translation_mm(const PoseResult& r, const Eigen::Isometry3d& truth) {
  return (r.estimate.T_camera_marker.translation() - truth.translation()).norm() * 1e3;
}

double rotation_deg(const PoseResult& r, const Eigen::Isometry3d& truth) {
  return PoseEstimator::angle_deg(r.estimate.T_camera_marker, truth);
}

TEST(PoseEstimator, ExactProjectionsGiveTheExactPose) {
  const PoseEstimator estimator(marker(), camera());
  std::mt19937 random(1);
  for (double z : {0.055, 0.07, 0.09}) {
    for (double tilt : {0.0, 0.4, 0.9}) {
      const Eigen::Isometry3d truth = view(z, tilt);
      const Observed o = observe(truth, 0.0, random);
      const PoseResult r = estimator.estimate(o.index, o.pixels, nullptr);
      ASSERT_TRUE(r.ok()) << r.message;
      // Float pixels (1e-5 px) limit the agreement.
      EXPECT_LT(translation_mm(r, truth), 1e-3) << z << " " << tilt;
      EXPECT_LT(rotation_deg(r, truth), 0.01) << z << " " << tilt;
      EXPECT_LT(r.estimate.rms_px, 1e-3);
      EXPECT_EQ(r.estimate.dots_used, 11);
    }
  }
}

TEST(PoseEstimator, WorksWithoutDistortionCoefficients) {
  stereo::CameraCalibration pinhole = camera();
  pinhole.D.clear();
  const PoseEstimator estimator(marker(), pinhole);
  const Eigen::Isometry3d truth = view(0.07, 0.4);
  cv::Matx33d R;
  cv::eigen2cv(Eigen::Matrix3d(truth.linear()), R);
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  std::vector<cv::Point3d> object;
  for (const MarkerDot& dot : marker().dots()) object.emplace_back(dot.x_m, dot.y_m, 0.0);
  std::vector<cv::Point2d> image;
  const cv::Vec3d tvec(truth.translation().x(), truth.translation().y(), truth.translation().z());
  cv::projectPoints(object, rvec, tvec, pinhole.K, cv::noArray(), image);
  std::vector<int> index(object.size());
  std::iota(index.begin(), index.end(), 0);
  const PoseResult r =
      estimator.estimate(index, std::vector<cv::Point2f>(image.begin(), image.end()), nullptr);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT(translation_mm(r, truth), 1e-3);
}

/// Log of a rotation (axis * angle).
Eigen::Vector3d log_rotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

TEST(PoseEstimator, CovarianceMatchesTheScatterOfNoisyEstimates) {
  const PoseEstimator estimator(marker(), camera());
  const Eigen::Isometry3d truth = view(0.07, 0.5);
  std::mt19937 random(2);
  constexpr int kTrials = 400;
  Eigen::Matrix<double, 6, 6> scatter = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> predicted = Eigen::Matrix<double, 6, 6>::Zero();
  for (int trial = 0; trial < kTrials; ++trial) {
    const Observed o = observe(truth, 0.4, random);
    const PoseResult r = estimator.estimate(o.index, o.pixels, nullptr);
    ASSERT_TRUE(r.ok()) << r.message;
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = r.estimate.T_camera_marker.translation() - truth.translation();
    // ROS order, rotation about the camera's axes: R_estimate = exp(theta) R_truth.
    e.tail<3>() = log_rotation(r.estimate.T_camera_marker.linear() * truth.linear().transpose());
    scatter += e * e.transpose() / kTrials;
    predicted += r.estimate.covariance / kTrials;
  }
  for (int k = 0; k < 6; ++k) {
    const double ratio = scatter(k, k) / predicted(k, k);
    EXPECT_GT(ratio, 0.7) << "axis " << k;
    EXPECT_LT(ratio, 1.4) << "axis " << k;
  }
  // The strongest correlation (tilt about x against y translation) has the right sign.
  const double predicted_corr = predicted(1, 3) / std::sqrt(predicted(1, 1) * predicted(3, 3));
  const double scatter_corr = scatter(1, 3) / std::sqrt(scatter(1, 1) * scatter(3, 3));
  EXPECT_NEAR(scatter_corr, predicted_corr, 0.2);
}

TEST(PoseEstimator, ResidualFloorKeepsTheCovarianceHonest) {
  const PoseEstimator estimator(marker(), camera());
  std::mt19937 random(3);
  const Eigen::Isometry3d truth = view(0.07, 0.3);
  const Observed o = observe(truth, 0.0, random);
  const PoseResult r = estimator.estimate(o.index, o.pixels, nullptr);
  ASSERT_TRUE(r.ok());
  // Perfect data: the sigma is the 0.1 px floor, not ~0: a few micrometres, not nanometres.
  EXPECT_GT(std::sqrt(r.estimate.covariance(2, 2)), 1e-6);
}

TEST(PoseEstimator, AMisplacedDotIsDropped) {
  const PoseEstimator estimator(marker(), camera());
  std::mt19937 random(4);
  const Eigen::Isometry3d truth = view(0.065, 0.3);
  Observed o = observe(truth, 0.1, random);
  o.pixels[4] += cv::Point2f(8.0F, -5.0F);
  const PoseResult r = estimator.estimate(o.index, o.pixels, nullptr);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.estimate.dots_used, 10);
  EXPECT_EQ(std::count(r.estimate.model_index.begin(), r.estimate.model_index.end(), 4), 0);
  EXPECT_LT(translation_mm(r, truth), 0.05);
}

TEST(PoseEstimator, WrongCorrespondencesNeverGiveAWrongPose) {
  const PoseEstimator estimator(marker(), camera());
  std::mt19937 random(5);
  const Eigen::Isometry3d truth = view(0.065, 0.3);
  for (const auto& [a, b] : {std::pair{0, 10}, std::pair{1, 8}, std::pair{5, 9}}) {
    Observed o = observe(truth, 0.1, random);
    std::swap(o.index[a], o.index[b]);
    std::swap(o.index[2], o.index[6]);
    const PoseResult r = estimator.estimate(o.index, o.pixels, nullptr);
    if (r.ok()) {
      EXPECT_LT(translation_mm(r, truth), 0.1) << a << "<->" << b;
      EXPECT_LT(rotation_deg(r, truth), 0.5) << a << "<->" << b;
    } else {
      EXPECT_FALSE(r.message.empty());
    }
  }
  // Mirrored: every dot given its left-right twin's index. No pose explains that.
  Observed o = observe(truth, 0.1, random);
  const std::vector<int> twin{3, 2, 1, 0, 6, 5, 4, 10, 9, 8, 7};
  for (int& j : o.index) j = twin[j];
  EXPECT_FALSE(estimator.estimate(o.index, o.pixels, nullptr).ok());
}

TEST(PoseEstimator, TooFewDotsAndFacingAwayAreRefused) {
  const PoseEstimator estimator(marker(), camera());
  std::mt19937 random(6);
  const Eigen::Isometry3d truth = view(0.065, 0.3);
  Observed o = observe(truth, 0.1, random);
  o.index.resize(4);
  o.pixels.resize(4);
  const PoseResult few = estimator.estimate(o.index, o.pixels, nullptr);
  EXPECT_EQ(few.check, PoseCheck::kTooFewDots);
  EXPECT_NE(few.message.find("need 5"), std::string::npos) << few.message;
  // The plate seen from behind (its dots mirrored in the image).
  Eigen::Isometry3d behind = truth;
  behind.linear() = truth.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY());
  const Observed back = observe(behind, 0.1, random);
  const PoseResult r = estimator.estimate(back.index, back.pixels, nullptr);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.check, PoseCheck::kAmbiguous) << r.message;
}

TEST(PoseEstimator, JumpsAreRefusedScaledByTheFramesSinceThePreviousPose) {
  const PoseEstimator estimator(marker(), camera());
  std::mt19937 random(7);
  const Eigen::Isometry3d truth = view(0.065, 0.3);
  const Observed o = observe(truth, 0.1, random);
  Eigen::Isometry3d previous = truth;
  previous.translation().x() += 0.025;
  const PoseResult jump = estimator.estimate(o.index, o.pixels, &previous);
  EXPECT_EQ(jump.check, PoseCheck::kJump);
  EXPECT_NE(jump.message.find("jumped 25.0 mm"), std::string::npos) << jump.message;
  EXPECT_TRUE(estimator.estimate(o.index, o.pixels, &previous, 3).ok());
  Eigen::Isometry3d turned = truth;
  turned.linear() = truth.linear() * Eigen::AngleAxisd(30.0 * kDeg, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(estimator.estimate(o.index, o.pixels, &turned).check, PoseCheck::kJump);
}

TEST(PoseEstimator, FlipAmbiguityIsRefusedUnlessThePreviousPoseDecides) {
  const PoseEstimator estimator(marker(), camera());
  std::mt19937 random(8);
  // Small and far: the plate spans ~35 px, tilted 12 degrees; the mirror-tilted pose
  // explains the dots within the noise.
  const Eigen::Isometry3d truth = view(0.24, 12.0 * kDeg);
  int refused = 0, decided = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Observed o = observe(truth, 0.3, random);
    const PoseResult r = estimator.estimate(o.index, o.pixels, nullptr);
    if (r.ok()) {
      EXPECT_LT(rotation_deg(r, truth), 8.0) << "a confident pose must be the right one";
    } else {
      EXPECT_EQ(r.check, PoseCheck::kAmbiguous) << r.message;
      ++refused;
    }
    // The previous pose picks the solution nearer to it, unless the noise has put both about
    // equally far from it (then it too must refuse).
    const PoseResult with_history = estimator.estimate(o.index, o.pixels, &truth);
    if (with_history.ok()) {
      EXPECT_LT(rotation_deg(with_history, truth), 8.0);
      decided += with_history.estimate.flip_chi2 < 16.0 ? 1 : 0;
    } else {
      EXPECT_EQ(with_history.check, PoseCheck::kAmbiguous);
    }
  }
  EXPECT_GE(refused, 10) << "the configuration is not ambiguous: the test proves nothing";
  EXPECT_GE(decided, 12);
  // Close and tilted the flip is decisive.
  const Observed near = observe(view(0.06, 0.5), 0.3, random);
  const PoseResult clear = estimator.estimate(near.index, near.pixels, nullptr);
  ASSERT_TRUE(clear.ok());
  EXPECT_GT(clear.estimate.flip_chi2, 100.0);
}

}  // namespace
}  // namespace endoscan::marker
