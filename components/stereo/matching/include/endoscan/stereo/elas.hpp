#pragma once
/// @file elas.hpp
/// ELAS: Efficient LArge-scale Stereo (Geiger, Roser, Urtasun, ACCV 2010).

#include "endoscan/stereo/dense_matcher.hpp"
#include "endoscan/stereo/descriptor_image.hpp"
#include "endoscan/stereo/disparity_grid.hpp"
#include "endoscan/stereo/disparity_matcher.hpp"
#include "endoscan/stereo/elas_parameters.hpp"
#include "endoscan/stereo/plane_triangulation.hpp"
#include "endoscan/stereo/post_processor.hpp"
#include "endoscan/stereo/support_point_filter.hpp"
#include "endoscan/stereo/support_point_matcher.hpp"

#include <string>
#include <vector>

namespace endoscan::stereo {

/// ELAS, implemented from the paper: robust support points on a grid, their Delaunay
/// triangulation as a piecewise-planar prior, per-pixel MAP matching of 16-byte Sobel
/// descriptors under that prior and a coarse candidate grid, left-right check and
/// post-processing. Computes both disparity maps (the check needs the right one). Threads
/// split rows into bands for descriptors, support points and dense matching; the result does
/// not depend on the thread count. Keeps its buffers between calls; not thread-safe.
class Elas : public DisparityMatcher {
 public:
  explicit Elas(const ElasParameters& parameters, int threads = 1);

  core::Status compute(const cv::Mat& left, const cv::Mat& right,
                       cv::Mat& disparity_left) override;
  /// Both maps (right pixel (u, v) matches left pixel (u + d, v)), CV_32F, 0 where invalid.
  core::Status compute_both(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity_left,
                            cv::Mat& disparity_right);
  std::string name() const override { return "elas"; }

  const ElasParameters& parameters() const { return parameters_; }
  /// The support points of the last call (after filtering, left image pixels).
  const std::vector<SupportPoint>& support_points() const { return grid_points_; }

 private:
  /// Per-image state.
  struct Side {
    DescriptorImage descriptors;
    std::vector<SupportPoint> points;  ///< this image's triangulation vertices
    std::vector<SupportPoint> grid_points;
    PlaneTriangulation triangulation;
    cv::Mat triangle_index;
    DisparityGrid grid;
    cv::Mat disparity;
  };

  void find_support_points();
  void prepare_prior(Side& side, cv::Size size);
  void finish(cv::Mat& internal, cv::Mat& out) const;

  ElasParameters parameters_;
  int threads_ = 1;
  SupportPointMatcher support_matcher_;
  SupportPointFilter support_filter_;
  DenseMatcher dense_matcher_;
  PostProcessor post_processor_;        ///< LR check and the left map
  PostProcessor right_post_processor_;  ///< the right map, concurrently with the left
  cv::Mat left_gray_, right_gray_;
  cv::Mat support_grid_;
  std::vector<SupportPoint> grid_points_;
  Side left_, right_;
};

}  // namespace endoscan::stereo
