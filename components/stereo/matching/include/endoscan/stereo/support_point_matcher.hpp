#pragma once
/// @file support_point_matcher.hpp
/// ELAS step 2: robust sparse matches ("support points") on a regular grid.

#include "endoscan/stereo/descriptor_image.hpp"
#include "endoscan/stereo/elas_parameters.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace endoscan::stereo {

/// A support point: left pixel (u, v) with disparity d (or, for the right image's
/// triangulation, right pixel (u, v)).
struct SupportPoint {
  int u = 0;
  int v = 0;
  int d = 0;
};

/// Matches every candidate_stepsize-th pixel of the left image over the whole disparity range,
/// comparing the descriptors at its four diagonal neighbours (u +- 2, v +- 2). A match is kept
/// when it is textured, unambiguous (best cost < support_threshold x the best other local
/// minimum of the cost curve, so a periodic pattern fails) and confirmed by matching back from
/// the right image within lr_threshold. The result is a grid (CV_16S, one cell per candidate,
/// disparity or -1), candidate (gu, gv) sitting at pixel (gu, gv) * step.
class SupportPointMatcher {
 public:
  explicit SupportPointMatcher(const ElasParameters& parameters);

  void match(const DescriptorImage& left, const DescriptorImage& right, int threads,
             cv::Mat& grid) const;
  /// The checked disparity of one left pixel, or -1.
  int match_point(const DescriptorImage& left, const DescriptorImage& right, int u, int v,
                  std::vector<int>& costs) const;
  /// One-sided search from `ref` into `other`, where the other pixel is u + sign * d; -1 if
  /// untextured or ambiguous. `costs` is scratch.
  int best_disparity(const DescriptorImage& ref, const DescriptorImage& other, int u, int v,
                     int sign, std::vector<int>& costs) const;

 private:
  bool is_unique(const int* costs, int count, int best) const;

  ElasParameters parameters_;
};

}  // namespace endoscan::stereo
