// Tests of the probe-rotation fit (R_D^I from a line scan) and its parameter file.
#include "probe_rotation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::cli {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRad = kPi / 180.0;

/// Difference of two angles in degrees, wrapped to [-180, 180].
double angle_error_deg(double a, double b) { return std::remainder(a - b, 360.0); }

/// Tip displacements of a raster line scan in D: 6 lines of 300 um along x_D, alternating,
/// 40 um steps along y_D between them, cut into 25 um pieces as the fit's intervals would be.
std::vector<Eigen::Vector2d> raster_tip_um() {
  std::vector<Eigen::Vector2d> out;
  for (int line = 0; line < 6; ++line) {
    const double sign = line % 2 == 0 ? 1.0 : -1.0;
    for (int piece = 0; piece < 12; ++piece) out.emplace_back(sign * 25.0, 0.0);
    for (int piece = 0; piece < 2; ++piece) out.emplace_back(0.0, 20.0);
  }
  return out;
}

/// What the mosaic reports for those displacements when the image is turned by theta about
/// z_D: T_D^I = Rz(theta), so m_I = Rz(-theta) d_D; `flip_y` mirrors the image's rows; noise
/// is Gaussian per axis (registration error).
std::vector<RotationSample> samples_for(double theta_deg, double noise_um, bool flip_y = false,
                                        const std::vector<Eigen::Vector2d>& tip = raster_tip_um()) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_um);
  const Eigen::Rotation2Dd R_image_tip(-theta_deg * kRad);
  std::vector<RotationSample> out;
  for (const Eigen::Vector2d& d : tip) {
    Eigen::Vector2d m = R_image_tip * d + Eigen::Vector2d(noise(rng), noise(rng));
    if (flip_y) m.y() = -m.y();
    out.push_back({d.x(), d.y(), m.x(), m.y()});
  }
  return out;
}

TEST(ProbeRotationFit, RecoversTheAngleTheMosaickerUndoes) {
  for (double theta : {0.0, 30.0, -100.0}) {
    const std::vector<RotationSample> samples = samples_for(theta, 0.5);
    RotationFit fit;
    ASSERT_TRUE(fit_image_rotation(samples, &fit)) << theta;
    EXPECT_LT(std::abs(angle_error_deg(fit.image_rotation_deg, theta)), 0.5) << theta;
    EXPECT_NEAR(fit.scale, 1.0, 0.01) << theta;
    // Two axes of 0.5 um noise: ~0.7 um per sample.
    EXPECT_NEAR(fit.rms_residual_um, 0.5 * std::sqrt(2.0), 0.2) << theta;
    EXPECT_EQ(fit.samples, 84);
    EXPECT_TRUE(fit.mirror_tested);
    EXPECT_FALSE(fit.mirrored);
    EXPECT_GT(fit.mirror_rms_residual_um, 10.0 * fit.rms_residual_um) << theta;
    // The mosaicker's T_D^I = Rz(image_rotation_deg) takes the mosaic's motion back onto the tip's.
    const Eigen::AngleAxisd T_tip_image(fit.image_rotation_deg * kRad, Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d back = T_tip_image * Eigen::Vector3d(samples[0].mosaic_dx_um, samples[0].mosaic_dy_um, 0);
    EXPECT_NEAR(back.x(), samples[0].tip_x_um, 2.0);
    EXPECT_NEAR(back.y(), samples[0].tip_y_um, 2.0);
  }
}

TEST(ProbeRotationFit, ScaleIsTheMosaicsOverTheTips) {
  std::vector<RotationSample> samples = samples_for(45.0, 0.0);
  for (RotationSample& s : samples) {
    s.mosaic_dx_um *= 0.9;
    s.mosaic_dy_um *= 0.9;
  }
  RotationFit fit;
  ASSERT_TRUE(fit_image_rotation(samples, &fit));
  EXPECT_NEAR(fit.image_rotation_deg, 45.0, 1e-9);
  EXPECT_NEAR(fit.scale, 0.9, 1e-9);
  EXPECT_NEAR(fit.rms_residual_um, 0.0, 1e-9);
}

TEST(ProbeRotationFit, AMirrorImageIsFlaggedNotFitted) {
  const std::vector<RotationSample> samples = samples_for(30.0, 0.5, /*flip_y=*/true);
  RotationFit fit;
  const core::Status s = fit_image_rotation(samples, &fit);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("mirror"), std::string::npos) << s.message();
  EXPECT_TRUE(fit.mirror_tested);
  EXPECT_TRUE(fit.mirrored);
  EXPECT_LT(fit.mirror_rms_residual_um, 1.0);
  EXPECT_GT(fit.rms_residual_um, 5.0);
  // m = F Rz(-30 deg) d, so the mirror model Rz(phi) F m ~ d (y flipped first) has phi = 30 deg.
  EXPECT_LT(std::abs(angle_error_deg(fit.mirror_rotation_deg, 30.0)), 0.5);
  EXPECT_FALSE(write_probe_rotation_yaml(::testing::TempDir() + "mirrored.yaml", fit));
}

TEST(ProbeRotationFit, ALineOnlyScanFitsButCannotTestForAMirror) {
  const std::vector<Eigen::Vector2d> line(10, Eigen::Vector2d(25.0, 0.0));
  RotationFit fit;
  ASSERT_TRUE(fit_image_rotation(samples_for(-100.0, 0.2, false, line), &fit));
  EXPECT_LT(std::abs(angle_error_deg(fit.image_rotation_deg, -100.0)), 0.5);
  EXPECT_FALSE(fit.mirror_tested);
  EXPECT_FALSE(fit.mirrored);
  // Along one line a mirror image looks like a rotation: it is fitted as one, not flagged.
  ASSERT_TRUE(fit_image_rotation(samples_for(30.0, 0.2, true, line), &fit));
  EXPECT_FALSE(fit.mirrored);
}

TEST(ProbeRotationFit, RefusesTooLittleData) {
  RotationFit fit;
  fit.image_rotation_deg = 77.0;
  const std::vector<RotationSample> all = samples_for(30.0, 0.1);
  core::Status s = fit_image_rotation({all.begin(), all.begin() + 2}, &fit);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("samples"), std::string::npos) << s.message();
  EXPECT_EQ(fit.image_rotation_deg, 77.0);  // untouched
  const std::vector<Eigen::Vector2d> tiny(5, Eigen::Vector2d(2.0, 1.0));
  s = fit_image_rotation(samples_for(30.0, 0.0, false, tiny), &fit);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("tip moved"), std::string::npos) << s.message();
  std::vector<RotationSample> still = all;
  for (RotationSample& r : still) r.mosaic_dx_um = r.mosaic_dy_um = 0.0;  // every frame invalid
  s = fit_image_rotation(still, &fit);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("mosaic moved"), std::string::npos) << s.message();
  std::vector<RotationSample> bad = all;
  bad[3].mosaic_dy_um = std::nan("");
  EXPECT_FALSE(fit_image_rotation(bad, &fit));
}

TEST(ProbeRotationFile, RoundTripsForTheMosaicker) {
  RotationFit fit;
  ASSERT_TRUE(fit_image_rotation(samples_for(-100.0, 0.5), &fit));
  const std::string path = ::testing::TempDir() + "probe_rotation_test/probe_rotation.yaml";
  std::filesystem::remove_all(::testing::TempDir() + "probe_rotation_test");
  ASSERT_TRUE(write_probe_rotation_yaml(path, fit, "2026-12-13T05:00:00Z"));
  double deg = 0.0;
  ASSERT_TRUE(read_probe_rotation_yaml(path, &deg));
  EXPECT_EQ(deg, fit.image_rotation_deg);  // full precision
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("mosaicker:\n  ros__parameters:\n    image_rotation_deg: "), std::string::npos) << text;
  EXPECT_NE(text.find("2026-12-13T05:00:00Z"), std::string::npos) << text;
  EXPECT_NE(text.find("84 samples"), std::string::npos) << text;
}

TEST(ProbeRotationFile, ReadingRejectsWhatTheMosaickerWouldNotTake) {
  const std::string dir = ::testing::TempDir() + "probe_rotation_bad/";
  std::filesystem::create_directories(dir);
  auto read = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + name) << text;
    double deg = 5.0;
    core::Status s = read_probe_rotation_yaml(dir + name, &deg);
    EXPECT_EQ(deg, 5.0) << name;
    return s;
  };
  EXPECT_NE(read("missing.yaml", "mosaicker:\n  ros__parameters:\n    region_id: a\n").message().find(
                "image_rotation_deg: missing"),
            std::string::npos);
  EXPECT_NE(read("text.yaml", "mosaicker:\n  ros__parameters:\n    image_rotation_deg: left\n").message().find(
                "not a number"),
            std::string::npos);
  EXPECT_FALSE(read("range.yaml", "mosaicker:\n  ros__parameters:\n    image_rotation_deg: 200\n"));
  EXPECT_FALSE(read("broken.yaml", "mosaicker: [\n"));
  double deg = 0.0;
  EXPECT_FALSE(read_probe_rotation_yaml(dir + "absent.yaml", &deg));
}

// The whole DDS-free chain: a timed line scan with the tip turned in the camera frame, the
// mosaic's 80 Hz shifts of an image turned by 30 deg (with a lost stretch), samples, fit.
TEST(ProbeRotationSamples, FromATimedPathAndTheMosaicShifts) {
  constexpr double kTheta = 30.0;
  constexpr std::int64_t kStart = 1'000'000'000, kSecond = 1'000'000'000;
  Eigen::Isometry3d T_camera_tip = Eigen::Isometry3d::Identity();
  T_camera_tip.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T_camera_tip.translation() = Eigen::Vector3d(0.01, -0.02, 0.1);
  // 300 um along x_D in 1 s, then 100 um along y_D in 1 s.
  std::vector<Eigen::Isometry3d> poses(3, T_camera_tip);
  poses[1].translation() += T_camera_tip.linear() * Eigen::Vector3d(300e-6, 0, 0);
  poses[2].translation() = poses[1].translation() + T_camera_tip.linear() * Eigen::Vector3d(0, 100e-6, 0);
  scan::TimedPath path;
  ASSERT_TRUE(path.set({kStart, kStart + kSecond, kStart + 2 * kSecond}, poses));
  // The tip follows the plan 50 ms late; frames every 12.5 ms; frames 60-69 lost.
  constexpr double kDelayS = 0.05;
  const Eigen::Rotation2Dd R_image_tip(-kTheta * kRad);
  std::vector<StampedShift> shifts;
  Eigen::Vector2d last_valid_um(0, 0);
  for (int k = 0; k < 180; ++k) {
    const std::int64_t stamp = kStart + std::int64_t{k} * 12'500'000;
    const Eigen::Isometry3d tip = path.sample(stamp - static_cast<std::int64_t>(kDelayS * 1e9)).pose;
    const Eigen::Vector3d in_tip = T_camera_tip.linear().transpose() * (tip.translation() - poses[0].translation());
    const Eigen::Vector2d now_um = R_image_tip * Eigen::Vector2d(in_tip.x(), in_tip.y()) * 1e6;
    const bool valid = k < 60 || k >= 70;
    shifts.push_back({stamp, valid ? now_um.x() - last_valid_um.x() : 0.0,
                      valid ? now_um.y() - last_valid_um.y() : 0.0, valid});
    if (valid) last_valid_um = now_um;
  }
  std::vector<RotationSample> samples;
  ASSERT_TRUE(rotation_samples(path, shifts, 0.1, kDelayS, &samples));
  ASSERT_GE(samples.size(), 15u);
  RotationFit fit;
  ASSERT_TRUE(fit_image_rotation(samples, &fit));
  EXPECT_NEAR(fit.image_rotation_deg, kTheta, 1e-6);
  EXPECT_NEAR(fit.scale, 1.0, 1e-6);
  EXPECT_TRUE(fit.mirror_tested);
  EXPECT_GT(fit.motion_um, 50.0);
  // Without the delay the corner is misjudged: a residual appears.
  ASSERT_TRUE(rotation_samples(path, shifts, 0.1, 0.0, &samples));
  ASSERT_TRUE(fit_image_rotation(samples, &fit));
  EXPECT_GT(fit.rms_residual_um, 0.1);
  EXPECT_FALSE(rotation_samples(scan::TimedPath(), shifts, 0.1, 0.0, &samples));
  EXPECT_FALSE(rotation_samples(path, shifts, 0.0, 0.0, &samples));
  std::swap(shifts[3], shifts[4]);
  EXPECT_FALSE(rotation_samples(path, shifts, 0.1, 0.0, &samples));
}

}  // namespace
}  // namespace endoscan::cli
