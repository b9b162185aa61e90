#include "stereo_test_data.hpp"

#include "endoscan/sim/camera_model.hpp"
#include "endoscan/sim/instrument.hpp"
#include "endoscan/sim/macro_texture.hpp"
#include "endoscan/sim/marker.hpp"
#include "endoscan/sim/stereo_renderer.hpp"
#include "endoscan/sim/surface.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace endoscan::stereo::test {

cv::Mat random_texture(cv::Size size, unsigned seed, int scale) {
  cv::Mat small(size.height / scale + 4, size.width / scale + 4, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(small, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::Mat big;
  cv::resize(small, big, cv::Size(small.cols * scale, small.rows * scale), 0, 0,
             cv::INTER_CUBIC);
  cv::Mat out;
  big(cv::Rect(0, 0, size.width, size.height)).convertTo(out, CV_8UC1);
  return out;
}

SyntheticPair plane_pair(cv::Size size, double d0, double a, double b, unsigned seed) {
  SyntheticPair pair;
  pair.left = random_texture(size, seed);
  cv::Mat map_x(size, CV_32FC1), map_y(size, CV_32FC1);
  pair.truth.create(size, CV_32FC1);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      // Right pixel x sees the left pixel u with u - d(u, v) = x.
      map_x.at<float>(v, u) = static_cast<float>((u + d0 + b * v) / (1.0 - a));
      map_y.at<float>(v, u) = static_cast<float>(v);
      pair.truth.at<float>(v, u) = static_cast<float>(d0 + a * u + b * v);
    }
  }
  cv::remap(pair.left, pair.right, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return pair;
}

ErrorStats error_stats(const cv::Mat& disparity, const cv::Mat& truth, const cv::Mat& mask,
                       double threshold_px) {
  std::vector<double> errors;
  long evaluated = 0;
  long bad = 0;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      const float t = truth.at<float>(v, u);
      if (mask.at<std::uint8_t>(v, u) == 0 || t <= 0.0F) {
        continue;
      }
      ++evaluated;
      const float d = disparity.at<float>(v, u);
      if (d <= 0.0F) {
        continue;
      }
      const double e = std::abs(static_cast<double>(d) - t);
      errors.push_back(e);
      bad += e > threshold_px ? 1 : 0;
    }
  }
  ErrorStats stats;
  if (evaluated == 0 || errors.empty()) {
    return stats;
  }
  const auto valid = static_cast<double>(errors.size());
  stats.density = valid / static_cast<double>(evaluated);
  std::nth_element(errors.begin(), errors.begin() + static_cast<long>(errors.size() / 2),
                   errors.end());
  stats.median_abs_px = errors[errors.size() / 2];
  stats.bad_rate = static_cast<double>(bad) / valid;
  stats.bad_all_rate = static_cast<double>(bad + evaluated - static_cast<long>(errors.size())) /
                       static_cast<double>(evaluated);
  return stats;
}

AloePair load_aloe() {
  const std::string dir = ENDOSCAN_OPENCV_DATA_DIR;
  AloePair pair;
  pair.left = cv::imread(dir + "/aloeL.jpg", cv::IMREAD_GRAYSCALE);
  pair.right = cv::imread(dir + "/aloeR.jpg", cv::IMREAD_GRAYSCALE);
  const cv::Mat gt = cv::imread(dir + "/aloeGT.png", cv::IMREAD_GRAYSCALE);
  if (pair.left.empty() || pair.right.empty() || gt.empty()) {
    throw std::runtime_error("Aloe data missing under " + dir + " (install opencv-doc)");
  }
  gt.convertTo(pair.truth, CV_32F);
  return pair;
}

namespace {

cv::Mat rectify(const sim::CameraInfo& info, const cv::Mat& raw, int interpolation) {
  const cv::Mat k(3, 3, CV_64F, const_cast<double*>(info.k.data()));
  const cv::Mat d(1, 5, CV_64F, const_cast<double*>(info.d.data()));
  const cv::Mat r(3, 3, CV_64F, const_cast<double*>(info.r.data()));
  const cv::Mat p(3, 4, CV_64F, const_cast<double*>(info.p.data()));
  cv::Mat map_x, map_y, out;
  cv::initUndistortRectifyMap(k, d, r, p.colRange(0, 3), raw.size(), CV_32FC1, map_x, map_y);
  cv::remap(raw, out, map_x, map_y, interpolation);
  return out;
}

sim::Pose tissue_pose() {
  sim::Pose pose = sim::Pose::Identity();
  pose.linear() = sim::rotation_aiming_z(sim::Vec3(0.0, std::sin(0.45), -std::cos(0.45)));
  pose.translation() = sim::Vec3(0.0, 0.0, 0.068);
  return pose;
}

}  // namespace

SimPair render_sim_pair() {
  const sim::StereoCamera camera = sim::make_stereo_camera();
  const sim::Surface surface(sim::SurfaceConfig{}, tissue_pose());
  const sim::MacroTexture texture{sim::MacroTextureConfig{}};
  const sim::Instrument instrument(
      sim::InstrumentConfig{},
      sim::Marker::load(ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml"));
  sim::StereoRenderer renderer(sim::StereoRendererConfig{}, camera, surface, texture,
                               instrument);
  const sim::StereoFrame frame = renderer.render_tissue_only();
  SimPair pair;
  cv::cvtColor(rectify(camera.left_info, frame.left_bgr, cv::INTER_LINEAR), pair.left,
               cv::COLOR_BGR2GRAY);
  cv::cvtColor(rectify(camera.right_info, frame.right_bgr, cv::INTER_LINEAR), pair.right,
               cv::COLOR_BGR2GRAY);
  const cv::Mat depth = rectify(camera.left_info, frame.left_depth_m, cv::INTER_NEAREST);
  const double fx_baseline = camera.left_info.p[0] * camera.baseline_m;
  pair.truth = cv::Mat::zeros(depth.size(), CV_32FC1);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      pair.truth.at<float>(v, u) = z > 0.0F ? static_cast<float>(fx_baseline / z) : 0.0F;
    }
  }
  return pair;
}

}  // namespace endoscan::stereo::test
