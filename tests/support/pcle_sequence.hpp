#pragma once
/// @file pcle_sequence.hpp
/// Test support: pCLE frame sequences with known truth, cut from the real tissue-paper
/// image of ../shared/data/fibre-bundle along raster and spiral paths.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace endoscan::test {

/// Frame side of the sequences, px (the architecture's 300x300 pCLE frame).
constexpr int kPcleFramePx = 300;

/// The tissue paper divided by its background (removes the real bundle's cores and
/// vignetting), lightly smoothed, mean 1, centred at (600, 600) of a 1200x1200 CV_32F
/// image; outside the bundle's disc it is 1. Frame centres should stay within ~280 px of
/// the centre. Empty if the images are missing from shared_dir + "/data/fibre-bundle/".
cv::Mat load_tissue_texture(const std::string& shared_dir);

/// A path of frame centres in texture pixels; consecutive centres are ~3 px apart, the
/// step varied by +-0.45 px so shifts are sub-pixel.
using FramePath = std::vector<cv::Point2d>;

/// Archimedean spiral about (600, 600), rings 70 px apart, out to a radius of 250 px.
FramePath spiral_path();
/// Four rows 80 px apart across 420 px, each overshooting by 30 px before a half turn.
FramePath raster_path();
/// Samples a dense polyline at the arc-length steps described at FramePath.
FramePath resample_path(const std::vector<cv::Point2d>& dense);

/// Renders 300x300 mono8 frames: texture at a sub-pixel centre (bicubic) times a fixed
/// response (the sim's honeycomb, or a plain disc), times 120 DN, plus a dark offset of
/// 6 DN and Gaussian noise (seeded by the frame index, so sequences repeat exactly).
class PcleFrameMaker {
 public:
  PcleFrameMaker(cv::Mat texture, cv::Mat response, double noise_dn = 4.0);
  cv::Mat frame(cv::Point2d centre, int index) const;

 private:
  cv::Mat texture_;
  cv::Mat response_;
  double noise_dn_;
};

}  // namespace endoscan::test
