#include "endoscan/stereo/stereo_rectifier.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace endoscan::stereo {
namespace {

using core::Status;

bool valid_distortion_count(std::size_t count) {
  return count == 0 || count == 4 || count == 5 || count == 8 || count == 12 || count == 14;
}

Status check_camera(const CameraCalibration& camera, const char* which) {
  const std::string name(which);
  if (camera.width_px <= 0 || camera.height_px <= 0) {
    return Status::error(name + ".image_width/image_height: empty image size");
  }
  if (!(camera.K(0, 0) > 0.0) || !(camera.K(1, 1) > 0.0)) {
    return Status::error(name + ".camera_matrix: focal lengths must be positive");
  }
  if (!valid_distortion_count(camera.D.size())) {
    return Status::error(name + ".distortion_coefficients: " + std::to_string(camera.D.size()) +
                         " coefficients (OpenCV takes 0, 4, 5, 8, 12 or 14)");
  }
  if (!(camera.P(0, 0) > 0.0) || !(camera.P(1, 1) > 0.0)) {
    return Status::error(name + ".projection_matrix: not a rectified projection (fx', fy' <= 0)");
  }
  return Status::ok();
}

Status check_pair(const StereoCalibration& calibration) {
  if (Status s = check_camera(calibration.left, "left"); !s) return s;
  if (Status s = check_camera(calibration.right, "right"); !s) return s;
  const CameraCalibration& l = calibration.left;
  const CameraCalibration& r = calibration.right;
  if (l.width_px != r.width_px || l.height_px != r.height_px) {
    return Status::error("left and right image sizes differ");
  }
  if (r.P(0, 3) == 0.0) return Status::error("right.projection_matrix: Tx = P[0][3] is 0 (no baseline)");
  if (std::abs(r.P(1, 3)) > std::abs(r.P(0, 3))) {
    return Status::error("right.projection_matrix: vertical stereo is not supported");
  }
  return Status::ok();
}

void make_maps(const CameraCalibration& camera, cv::Mat* map_x, cv::Mat* map_y) {
  const cv::Size size(camera.width_px, camera.height_px);
  cv::initUndistortRectifyMap(cv::Mat(camera.K), cv::Mat(camera.D), cv::Mat(camera.R),
                              cv::Mat(camera.P), size, CV_32FC1, *map_x, *map_y);
}

/// Q as cv::stereoRectify builds it from the two rectified projections.
cv::Matx44d reprojection_matrix(const cv::Matx34d& P_left, const cv::Matx34d& P_right) {
  const double f = P_left(0, 0);
  const double cx = P_left(0, 2);
  const double cy = P_left(1, 2);
  const double cx_right = P_right(0, 2);
  const double tx = P_right(0, 3) / P_right(0, 0);
  return {1.0, 0.0, 0.0, -cx,  //
          0.0, 1.0, 0.0, -cy,  //
          0.0, 0.0, 0.0, f,    //
          0.0, 0.0, -1.0 / tx, (cx - cx_right) / tx};
}

}  // namespace

Status StereoRectifier::init(const StereoCalibration& calibration) {
  if (Status s = check_pair(calibration); !s) return s;
  image_size_ = cv::Size(calibration.left.width_px, calibration.left.height_px);
  make_maps(calibration.left, &left_map_x_, &left_map_y_);
  make_maps(calibration.right, &right_map_x_, &right_map_y_);
  P_left_ = calibration.left.P;
  P_right_ = calibration.right.P;
  Q_ = reprojection_matrix(P_left_, P_right_);
  focal_px_ = P_left_(0, 0);
  baseline_m_ = -P_right_(0, 3) / P_right_(0, 0);
  return Status::ok();
}

Status StereoRectifier::check_image(const cv::Mat& image, const char* which) const {
  if (image.empty()) return Status::error(std::string(which) + " image is empty");
  if (image.size() != image_size_) {
    return Status::error(std::string(which) + " image is " + std::to_string(image.cols) + "x" +
                         std::to_string(image.rows) + ", the calibration is for " +
                         std::to_string(image_size_.width) + "x" +
                         std::to_string(image_size_.height));
  }
  return Status::ok();
}

Status StereoRectifier::rectify(const cv::Mat& left_raw, const cv::Mat& right_raw,
                                cv::Mat* left_rect, cv::Mat* right_rect) const {
  if (!ready()) return Status::error("StereoRectifier: rectify() before a successful init()");
  if (Status s = check_image(left_raw, "left"); !s) return s;
  if (Status s = check_image(right_raw, "right"); !s) return s;
  cv::remap(left_raw, *left_rect, left_map_x_, left_map_y_, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT);
  cv::remap(right_raw, *right_rect, right_map_x_, right_map_y_, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT);
  return Status::ok();
}

}  // namespace endoscan::stereo
