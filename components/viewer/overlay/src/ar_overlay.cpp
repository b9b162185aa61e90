#include "endoscan/viewer/ar_overlay.hpp"

#include <opencv2/imgproc.hpp>

#include <array>
#include <vector>

namespace endoscan::viewer {
namespace {

constexpr double kMinDepthM = 1e-3;  // a corner nearer than 1 mm to the camera cannot be drawn

core::Status check(const cv::Mat& frame, const Eigen::Isometry3d& T, const OverlayOptions& o, const cv::Mat* image) {
  if (image == nullptr || image->empty() || image->type() != CV_8UC3) {
    return core::Status::error("overlay: the camera image must be 8-bit colour");
  }
  if (frame.empty() || frame.type() != CV_8UC1) return core::Status::error("overlay: the pCLE frame must be mono8");
  if (!T.matrix().allFinite()) return core::Status::error("overlay: the plane's pose is not finite");
  if (!(o.size_m > 0.0) || !(o.opacity >= 0.0 && o.opacity <= 1.0)) {
    return core::Status::error("overlay: size_m must be > 0 and opacity in [0, 1]");
  }
  return core::Status::ok();
}

}  // namespace

core::Status overlay_on_plane(const cv::Mat& frame, const Eigen::Matrix3d& K, const Eigen::Isometry3d& T_camera_plane,
                              const OverlayOptions& options, cv::Mat* image) {
  if (core::Status s = check(frame, T_camera_plane, options, image); !s) return s;
  const double h = 0.5 * options.size_m;
  // Frame corners (columns right, rows down) at the plane's (-h, -h), (h, -h), (h, h), (-h, h).
  const std::array<Eigen::Vector3d, 4> corners = {Eigen::Vector3d(-h, -h, 0.0), Eigen::Vector3d(h, -h, 0.0),
                                                  Eigen::Vector3d(h, h, 0.0), Eigen::Vector3d(-h, h, 0.0)};
  std::vector<cv::Point2f> to(4);
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Eigen::Vector3d p = T_camera_plane * corners[i];
    if (p.z() < kMinDepthM) return core::Status::error("overlay: the plane is behind the camera");
    const Eigen::Vector3d uv = K * (p / p.z());
    to[i] = cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
  }
  const auto w = static_cast<float>(frame.cols);
  const auto ht = static_cast<float>(frame.rows);
  const std::vector<cv::Point2f> from = {{0.0F, 0.0F}, {w, 0.0F}, {w, ht}, {0.0F, ht}};
  const cv::Mat H = cv::getPerspectiveTransform(from, to);
  cv::Mat mask(frame.size(), CV_8UC1, cv::Scalar(options.disc ? 0 : 255));
  if (options.disc) cv::circle(mask, {frame.cols / 2, frame.rows / 2}, std::min(frame.cols, frame.rows) / 2, 255, cv::FILLED);
  cv::Mat warped, warped_mask, colour;
  cv::cvtColor(frame, colour, cv::COLOR_GRAY2BGR);
  cv::warpPerspective(colour, warped, H, image->size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::warpPerspective(mask, warped_mask, H, image->size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT);
  cv::Mat blended;
  cv::addWeighted(warped, options.opacity, *image, 1.0 - options.opacity, 0.0, blended);
  blended.copyTo(*image, warped_mask);
  return core::Status::ok();
}

}  // namespace endoscan::viewer
