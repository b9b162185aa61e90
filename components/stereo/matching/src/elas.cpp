#include "endoscan/stereo/elas.hpp"

#include "row_bands.hpp"

#include <algorithm>
#include <string>

namespace endoscan::stereo {
namespace {

/// Smaller images leave no room for descriptors and support points.
constexpr int kMinImageSidePx = 16;

}  // namespace

Elas::Elas(const ElasParameters& parameters, int threads)
    : parameters_(parameters),
      threads_(std::max(1, threads)),
      support_matcher_(parameters),
      support_filter_(parameters),
      dense_matcher_(parameters),
      post_processor_(parameters, parameters.postprocess_only_left ? threads_ : threads_ / 2),
      right_post_processor_(parameters, 1) {}

core::Status Elas::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity_left) {
  cv::Mat unused_right;
  return compute_both(left, right, disparity_left, unused_right);
}

core::Status Elas::compute_both(const cv::Mat& left, const cv::Mat& right,
                                cv::Mat& disparity_left, cv::Mat& disparity_right) {
  if (core::Status valid = parameters_.validate(); !valid) {
    return valid;
  }
  if (core::Status valid = prepare_stereo_pair(left, right, parameters_.disp_min,
                                               parameters_.disp_max, left_gray_, right_gray_);
      !valid) {
    return valid;
  }
  if (left_gray_.cols < kMinImageSidePx || left_gray_.rows < kMinImageSidePx) {
    return core::Status::error("Elas: images must be at least " +
                               std::to_string(kMinImageSidePx) + " px on each side");
  }
  left_.descriptors.compute(left_gray_, threads_);
  right_.descriptors.compute(right_gray_, threads_);
  find_support_points();
  const cv::Size size = left_gray_.size();
  run_pair(threads_, [&] { prepare_prior(left_, size); }, [&] { prepare_prior(right_, size); });
  dense_matcher_.match({&left_.descriptors, &right_.descriptors, -1, &left_.triangulation.planes(),
                        &left_.triangle_index, &left_.grid},
                       threads_, left_.disparity);
  dense_matcher_.match({&right_.descriptors, &left_.descriptors, +1,
                        &right_.triangulation.planes(), &right_.triangle_index, &right_.grid},
                       threads_, right_.disparity);
  post_processor_.left_right_check(left_.disparity, right_.disparity);
  if (parameters_.postprocess_only_left) {
    post_processor_.process(left_.disparity);
  } else {
    run_pair(threads_, [&] { post_processor_.process(left_.disparity); },
             [&] { right_post_processor_.process(right_.disparity); });
  }
  finish(left_.disparity, disparity_left);
  finish(right_.disparity, disparity_right);
  return core::Status::ok();
}

void Elas::find_support_points() {
  support_matcher_.match(left_.descriptors, right_.descriptors, threads_, support_grid_);
  support_filter_.remove_inconsistent(support_grid_, threads_);
  // The candidate grids take every consistent point; the triangulations only the
  // non-redundant ones (a redundant point lies on its neighbours' plane anyway).
  SupportPointFilter::to_points(support_grid_, parameters_.candidate_stepsize, grid_points_);
  left_.grid_points = grid_points_;
  SupportPointFilter::to_right_image(grid_points_, right_.grid_points);
  support_filter_.remove_redundant(support_grid_);
  SupportPointFilter::to_points(support_grid_, parameters_.candidate_stepsize, left_.points);
  SupportPointFilter::to_right_image(left_.points, right_.points);
  if (parameters_.add_corners) {
    SupportPointFilter::add_corners(left_gray_.size(), left_.points);
    SupportPointFilter::add_corners(left_gray_.size(), right_.points);
  }
}

void Elas::prepare_prior(Side& side, cv::Size size) {
  side.triangulation.build(side.points, size);
  side.triangulation.rasterise(side.triangle_index);
  side.grid.build(side.grid_points, size, parameters_.grid_size, parameters_.disp_min,
                  parameters_.disp_max);
}

void Elas::finish(cv::Mat& internal, cv::Mat& out) const {
  // The interface's convention: 0 = invalid.
  cv::max(internal, 0.0F, out);
}

}  // namespace endoscan::stereo
