#include "pcle_sequence.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdint>
#include <utility>

namespace endoscan::test {

cv::Mat load_tissue_texture(const std::string& shared_dir) {
  const std::string dir = shared_dir + "/data/fibre-bundle/";
  cv::Mat paper = cv::imread(dir + "tissue_paper.tif", cv::IMREAD_GRAYSCALE);
  cv::Mat back = cv::imread(dir + "tissue_paper_back.tif", cv::IMREAD_GRAYSCALE);
  if (paper.empty() || back.empty()) {
    return {};
  }
  paper.convertTo(paper, CV_32F);
  back.convertTo(back, CV_32F);
  double back_max = 0.0;
  cv::minMaxLoc(back, nullptr, &back_max);
  cv::Mat inside = back > 0.3 * back_max;
  cv::erode(inside, inside, cv::Mat(), cv::Point(-1, -1), 8);
  const cv::Moments disc = cv::moments(inside, true);
  const cv::Point centre(static_cast<int>(disc.m10 / disc.m00),
                         static_cast<int>(disc.m01 / disc.m00));
  cv::Mat ratio;
  cv::divide(paper, cv::max(back, 1.0), ratio);
  cv::GaussianBlur(ratio, ratio, cv::Size(), 1.5);
  ratio /= cv::mean(ratio, inside)[0];
  ratio.setTo(1.0, ~inside);
  cv::Mat texture(1200, 1200, CV_32F, cv::Scalar(1.0));
  const cv::Rect src(centre.x - 470, centre.y - 470, 940, 940);
  const cv::Rect clipped = src & cv::Rect(0, 0, ratio.cols, ratio.rows);
  ratio(clipped).copyTo(
      texture(cv::Rect(clipped.tl() - src.tl() + cv::Point(130, 130), clipped.size())));
  return texture;
}

FramePath resample_path(const std::vector<cv::Point2d>& dense) {
  FramePath path;
  path.push_back(dense.front());
  double to_next = 3.0;
  int step = 0;
  for (std::size_t i = 1; i < dense.size(); ++i) {
    const cv::Point2d a = dense[i - 1];
    const cv::Point2d d = dense[i] - a;
    const double len = std::hypot(d.x, d.y);
    double at = 0.0;
    while (len - at >= to_next) {
      at += to_next;
      path.push_back(a + d * (at / len));
      to_next = 3.0 + 0.45 * std::sin(0.37 * ++step);
    }
    to_next -= len - at;
  }
  return path;
}

FramePath spiral_path() {
  std::vector<cv::Point2d> dense;
  const double b = 70.0 / (2.0 * CV_PI);
  for (double theta = 0.5; b * theta < 250.0; theta += 0.002) {
    dense.emplace_back(600.0 + b * theta * std::cos(theta), 600.0 + b * theta * std::sin(theta));
  }
  return resample_path(dense);
}

FramePath raster_path() {
  std::vector<cv::Point2d> dense;
  for (int row = 0; row < 4; ++row) {
    const double y = 600.0 - 120.0 + 80.0 * row;
    const double dir = row % 2 == 0 ? 1.0 : -1.0;
    for (int step = 0; step <= 840; ++step) {
      const double x = -210.0 + 0.5 * step;
      dense.emplace_back(600.0 + dir * x, y);
    }
    for (double a = -CV_PI / 2; row < 3 && a <= CV_PI / 2; a += 0.01) {
      dense.emplace_back(600.0 + dir * (210.0 + 40.0 * std::cos(a)),
                         y + 40.0 + 40.0 * std::sin(a));
    }
  }
  return resample_path(dense);
}

PcleFrameMaker::PcleFrameMaker(cv::Mat texture, cv::Mat response, double noise_dn)
    : texture_(std::move(texture)), response_(std::move(response)), noise_dn_(noise_dn) {}

cv::Mat PcleFrameMaker::frame(cv::Point2d centre, int index) const {
  const double half = (kPcleFramePx - 1) / 2.0;
  const cv::Matx23d m(1, 0, centre.x - half, 0, 1, centre.y - half);
  cv::Mat signal;
  cv::warpAffine(texture_, signal, m, cv::Size(kPcleFramePx, kPcleFramePx),
                 cv::INTER_CUBIC | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
  signal = signal.mul(response_, 120.0);
  cv::Mat noise(signal.size(), CV_32F);
  cv::RNG rng(1000 + static_cast<std::uint64_t>(index));
  rng.fill(noise, cv::RNG::NORMAL, 6.0, noise_dn_);
  signal += noise;
  cv::Mat out;
  signal.convertTo(out, CV_8U);
  return out;
}

}  // namespace endoscan::test
