#include "endoscan/marker/dot_tracker.hpp"

#include <opencv2/video/tracking.hpp>

#include <chrono>
#include <cmath>

namespace endoscan::marker {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

cv::Rect crop_around(const std::vector<cv::Point2f>& points, int margin_px, const cv::Size& size) {
  const cv::Rect box = cv::boundingRect(points);
  return cv::Rect(box.x - margin_px, box.y - margin_px, box.width + 2 * margin_px,
                  box.height + 2 * margin_px) &
         cv::Rect(0, 0, size.width, size.height);
}

}  // namespace

DotTracker::DotTracker(const DotTrackerOptions& options, const DotDetectorOptions& detector)
    : options_(options), detector_(detector) {}

std::vector<cv::Point2f> DotTracker::flow(const cv::Mat& previous_grey, const cv::Mat& grey,
                                          const std::vector<cv::Point2f>& from,
                                          std::vector<bool>* ok) const {
  const cv::Rect crop = crop_around(from, options_.crop_margin_px, grey.size());
  const cv::Point2f offset(static_cast<float>(crop.x), static_cast<float>(crop.y));
  std::vector<cv::Point2f> start, forward, backward;
  for (const cv::Point2f& p : from) start.push_back(p - offset);
  std::vector<uchar> status_forward, status_backward;
  std::vector<float> error;
  const cv::Size window(options_.lk_window_px, options_.lk_window_px);
  const cv::TermCriteria stop(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03);
  cv::calcOpticalFlowPyrLK(previous_grey(crop), grey(crop), start, forward, status_forward, error,
                           window, options_.lk_pyramid_levels, stop);
  cv::calcOpticalFlowPyrLK(grey(crop), previous_grey(crop), forward, backward, status_backward,
                           error, window, options_.lk_pyramid_levels, stop);
  ok->assign(from.size(), false);
  for (std::size_t i = 0; i < from.size(); ++i) {
    const cv::Point2f miss = backward[i] - start[i];
    (*ok)[i] = status_forward[i] != 0 && status_backward[i] != 0 &&
               std::hypot(miss.x, miss.y) <= options_.max_forward_backward_px;
    forward[i] += offset;
  }
  return forward;
}

std::vector<TrackedDot> DotTracker::track(const cv::Mat& previous_grey, const cv::Mat& grey,
                                          const std::vector<TrackedDot>& previous,
                                          double* flow_ms, double* refine_ms) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<TrackedDot> moved;
  if (!previous.empty() && previous_grey.size() == grey.size()) {
    std::vector<cv::Point2f> from;
    from.reserve(previous.size());
    for (const TrackedDot& dot : previous) from.push_back(dot.pixel);
    std::vector<bool> ok;
    const std::vector<cv::Point2f> to = flow(previous_grey, grey, from, &ok);
    for (std::size_t i = 0; i < previous.size(); ++i) {
      if (ok[i]) moved.push_back({previous[i].model_index, to[i], previous[i].diameter_px});
    }
  }
  *flow_ms = elapsed_ms(start);
  const auto refine_start = std::chrono::steady_clock::now();
  std::vector<TrackedDot> found = refine(grey, moved, options_.max_refine_shift_px);
  *refine_ms = elapsed_ms(refine_start);
  return found;
}

std::vector<TrackedDot> DotTracker::refine(const cv::Mat& grey,
                                           const std::vector<TrackedDot>& predicted,
                                           double max_shift_px) {
  std::vector<TrackedDot> found;
  for (const TrackedDot& dot : predicted) {
    DotBlob blob;
    if (!detector_.find_near(grey, dot.pixel, dot.diameter_px, max_shift_px, &blob)) continue;
    found.push_back({dot.model_index,
                     cv::Point2f(static_cast<float>(blob.centre_px.x),
                                 static_cast<float>(blob.centre_px.y)),
                     blob.major_diameter_px});
  }
  return found;
}

}  // namespace endoscan::marker
