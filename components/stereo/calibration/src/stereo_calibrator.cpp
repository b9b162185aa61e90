#include "endoscan/stereo/stereo_calibrator.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace endoscan::stereo {
namespace {

using core::Status;
using Corners = std::vector<cv::Point2f>;

Status check_options(const StereoCalibrationOptions& options) {
  if (!(options.square_mm > 0.0) || !std::isfinite(options.square_mm)) {
    char value[32];
    std::snprintf(value, sizeof(value), "%g", options.square_mm);
    return Status::error(std::string("square_mm: must be positive, got ") + value);
  }
  if (options.board_inner_corners.width < 2 || options.board_inner_corners.height < 2) {
    return Status::error("board: needs at least 2x2 inner corners");
  }
  if (!(options.outlier_factor > 1.0)) return Status::error("outlier_factor: must be above 1");
  if (options.min_views < 3) return Status::error("min_views: must be at least 3");
  if (options.radial_coefficients != 2 && options.radial_coefficients != 3) {
    return Status::error("radial_coefficients: must be 2 or 3");
  }
  return Status::ok();
}

Status check_files(const StereoCalibrationOptions& options) {
  if (options.left_files.size() != options.right_files.size()) {
    return Status::error("left and right file counts differ: " +
                         std::to_string(options.left_files.size()) + " left, " +
                         std::to_string(options.right_files.size()) + " right");
  }
  if (options.left_files.empty()) return Status::error("no image files given");
  return Status::ok();
}

/// Half-size of the cornerSubPix window: large for accuracy, but under half the corner spacing
/// so that a window never reaches a neighbouring corner.
int subpix_half_window_px(const Corners& corners, const cv::Size& board) {
  double spacing_px = 1e9;
  const auto width = static_cast<std::size_t>(board.width);
  for (std::size_t row = 0; row < static_cast<std::size_t>(board.height); ++row) {
    for (std::size_t col = 0; col + 1 < width; ++col) {
      const std::size_t i = row * width + col;
      spacing_px = std::min(spacing_px, cv::norm(corners[i + 1] - corners[i]));
    }
  }
  return std::clamp(static_cast<int>(spacing_px * 0.4), 2, 11);
}

}  // namespace

Corners find_chessboard_corners(const cv::Mat& gray, const cv::Size& board) {
  Corners corners;
  // FAST_CHECK rejects images without a board in milliseconds instead of seconds.
  const int flags =
      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK;
  if (!cv::findChessboardCorners(gray, board, corners, flags)) return {};
  const int half = subpix_half_window_px(corners, board);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  return corners;
}

namespace {

std::string size_text(const cv::Size& size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

/// Reads one image as grey; every image must have the size of the first one (`first_path`).
Status load_gray(const std::string& path, const std::string& first_path, cv::Size* expected_size,
                 cv::Mat* gray) {
  *gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (gray->empty()) return Status::error(path + ": cannot read the image (missing, empty or not an image)");
  if (expected_size->empty()) *expected_size = gray->size();
  if (gray->size() != *expected_size) {
    return Status::error(path + ": image is " + size_text(gray->size()) + ", but " + first_path +
                         " is " + size_text(*expected_size));
  }
  return Status::ok();
}

/// A 9x6 board's corner order is ambiguous up to a half turn; the two cameras of a pair see
/// the board the same way up, so the right detection is turned to agree with the left one.
void align_order(const Corners& left, Corners* right) {
  const cv::Point2f left_dir = left.back() - left.front();
  const cv::Point2f right_dir = right->back() - right->front();
  if (left_dir.dot(right_dir) < 0.0F) std::reverse(right->begin(), right->end());
}

std::vector<cv::Point3f> board_points_m(const StereoCalibrationOptions& options) {
  const float square_m = static_cast<float>(options.square_mm * 1e-3);
  std::vector<cv::Point3f> points;
  for (int row = 0; row < options.board_inner_corners.height; ++row) {
    for (int col = 0; col < options.board_inner_corners.width; ++col) {
      points.emplace_back(static_cast<float>(col) * square_m, static_cast<float>(row) * square_m,
                          0.0F);
    }
  }
  return points;
}

/// One camera's result over a set of views.
struct MonoResult {
  cv::Mat K, D;
  std::vector<double> view_rms_px;
  double rms_px = 0.0;
};

double view_rms_px(const std::vector<cv::Point3f>& object, const Corners& image,
                   const MonoResult& mono, const cv::Mat& rvec, const cv::Mat& tvec) {
  Corners projected;
  cv::projectPoints(object, rvec, tvec, mono.K, mono.D, projected);
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const cv::Point2f e = projected[i] - image[i];
    sum_sq += static_cast<double>(e.dot(e));
  }
  return std::sqrt(sum_sq / static_cast<double>(image.size()));
}

MonoResult calibrate_mono(const std::vector<std::vector<cv::Point3f>>& object,
                          const std::vector<Corners>& image, const cv::Size& size, int flags) {
  MonoResult mono;
  std::vector<cv::Mat> rvecs, tvecs;
  const cv::TermCriteria criteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-9);
  mono.rms_px = cv::calibrateCamera(object, image, size, mono.K, mono.D, rvecs, tvecs, flags, criteria);
  for (std::size_t v = 0; v < image.size(); ++v) {
    mono.view_rms_px.push_back(view_rms_px(object[v], image[v], mono, rvecs[v], tvecs[v]));
  }
  return mono;
}

/// Everything one calibration pass over a chosen set of views produces.
struct Pass {
  MonoResult left, right;
  cv::Mat R, T;
  double rms_stereo_px = 0.0;
};

Pass run_pass(const StereoCalibrationOptions& options, const cv::Size& size,
              const std::vector<ViewCorners>& views, const std::vector<std::size_t>& used) {
  std::vector<std::vector<cv::Point3f>> object(used.size(), board_points_m(options));
  std::vector<Corners> left, right;
  for (const std::size_t v : used) {
    left.push_back(views[v].left);
    right.push_back(views[v].right);
  }
  Pass pass;
  const int mono_flags = options.radial_coefficients == 2 ? cv::CALIB_FIX_K3 : 0;
  pass.left = calibrate_mono(object, left, size, mono_flags);
  pass.right = calibrate_mono(object, right, size, mono_flags);
  const int flags = options.refine_intrinsics_jointly
                        ? cv::CALIB_USE_INTRINSIC_GUESS | mono_flags
                        : cv::CALIB_FIX_INTRINSIC;
  cv::Mat E, F;
  const cv::TermCriteria criteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-9);
  pass.rms_stereo_px = cv::stereoCalibrate(object, left, right, pass.left.K, pass.left.D,
                                           pass.right.K, pass.right.D, size, pass.R, pass.T, E,
                                           F, flags, criteria);
  return pass;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

/// Fills the report's per-view RMS for `used` and flags outliers; returns the views to keep.
std::vector<std::size_t> flag_outliers(const StereoCalibrationOptions& options, const Pass& pass,
                                       const std::vector<std::size_t>& used,
                                       StereoCalibrationReport* report) {
  std::vector<double> worst;
  for (std::size_t i = 0; i < used.size(); ++i) {
    ViewReport& view = report->views[used[i]];
    view.rms_left_px = pass.left.view_rms_px[i];
    view.rms_right_px = pass.right.view_rms_px[i];
    worst.push_back(std::max(view.rms_left_px, view.rms_right_px));
  }
  const double limit_px = std::max(options.outlier_factor * median(worst), options.outlier_floor_px);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < used.size(); ++i) {
    report->views[used[i]].outlier = worst[i] > limit_px;
    if (!report->views[used[i]].outlier) kept.push_back(used[i]);
  }
  return kept;
}

CameraCalibration camera_result(const char* name, const cv::Size& size, const MonoResult& mono,
                                const cv::Mat& R, const cv::Mat& P) {
  CameraCalibration camera;
  camera.camera_name = name;
  camera.width_px = size.width;
  camera.height_px = size.height;
  camera.K = cv::Matx33d(mono.K);
  camera.D.assign(mono.D.begin<double>(), mono.D.end<double>());
  camera.R = cv::Matx33d(R);
  camera.P = cv::Matx34d(P);
  return camera;
}

StereoCalibration stereo_result(const cv::Size& size, const Pass& pass) {
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(pass.left.K, pass.left.D, pass.right.K, pass.right.D, size, pass.R, pass.T,
                    R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0);
  StereoCalibration result;
  result.left = camera_result("left", size, pass.left, R1, P1);
  result.right = camera_result("right", size, pass.right, R2, P2);
  result.R_right_left = cv::Matx33d(pass.R);
  result.T_right_left_m = cv::Vec3d(pass.T.at<double>(0), pass.T.at<double>(1), pass.T.at<double>(2));
  result.rms_px = pass.rms_stereo_px;
  return result;
}

Status too_few_views(const StereoCalibrationOptions& options, std::size_t usable,
                     std::size_t total, const char* why) {
  return Status::error("board " + std::to_string(options.board_inner_corners.width) + "x" +
                       std::to_string(options.board_inner_corners.height) + " " + why +
                       " in only " + std::to_string(usable) + " of " + std::to_string(total) +
                       " pairs (need " + std::to_string(options.min_views) + ")");
}

}  // namespace

Status detect_corners(const StereoCalibrationOptions& options, cv::Size* image_size,
                      std::vector<ViewCorners>* views) {
  if (Status s = check_files(options); !s) return s;
  *image_size = cv::Size();
  views->clear();
  for (std::size_t i = 0; i < options.left_files.size(); ++i) {
    ViewCorners view{options.left_files[i], options.right_files[i], {}, {}};
    cv::Mat left, right;
    const std::string& first = options.left_files.front();
    if (Status s = load_gray(view.left_file, first, image_size, &left); !s) return s;
    if (Status s = load_gray(view.right_file, first, image_size, &right); !s) return s;
    view.left = find_chessboard_corners(left, options.board_inner_corners);
    if (!view.left.empty()) view.right = find_chessboard_corners(right, options.board_inner_corners);
    if (view.found()) {
      align_order(view.left, &view.right);
    } else {
      view.left.clear();
    }
    views->push_back(std::move(view));
  }
  return Status::ok();
}

Status calibrate_from_corners(const StereoCalibrationOptions& options, const cv::Size& image_size,
                              const std::vector<ViewCorners>& views, StereoCalibration* result,
                              StereoCalibrationReport* report) {
  if (Status s = check_options(options); !s) return s;
  const std::size_t corner_count =
      static_cast<std::size_t>(options.board_inner_corners.area());
  StereoCalibrationReport out;
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const ViewCorners& v = views[i];
    const bool found = v.found() && v.left.size() == corner_count && v.right.size() == corner_count;
    out.views.push_back(ViewReport{v.left_file, v.right_file, found, 0.0, 0.0, false});
    if (found) used.push_back(i);
  }
  const auto min_views = static_cast<std::size_t>(options.min_views);
  if (used.size() < min_views) return too_few_views(options, used.size(), views.size(), "found");
  Pass pass = run_pass(options, image_size, views, used);
  const std::vector<std::size_t> kept = flag_outliers(options, pass, used, &out);
  if (kept.size() < min_views) {
    return too_few_views(options, kept.size(), views.size(), "consistent (not an outlier)");
  }
  if (kept.size() < used.size()) {
    pass = run_pass(options, image_size, views, kept);
    for (std::size_t i = 0; i < kept.size(); ++i) {
      out.views[kept[i]].rms_left_px = pass.left.view_rms_px[i];
      out.views[kept[i]].rms_right_px = pass.right.view_rms_px[i];
    }
  }
  *result = stereo_result(image_size, pass);
  out.rms_left_px = pass.left.rms_px;
  out.rms_right_px = pass.right.rms_px;
  out.rms_stereo_px = pass.rms_stereo_px;
  out.views_used = static_cast<int>(kept.size());
  if (report != nullptr) *report = std::move(out);
  return Status::ok();
}

Status calibrate_stereo(const StereoCalibrationOptions& options, StereoCalibration* result,
                        StereoCalibrationReport* report) {
  if (Status s = check_options(options); !s) return s;
  cv::Size image_size;
  std::vector<ViewCorners> views;
  if (Status s = detect_corners(options, &image_size, &views); !s) return s;
  return calibrate_from_corners(options, image_size, views, result, report);
}

}  // namespace endoscan::stereo
