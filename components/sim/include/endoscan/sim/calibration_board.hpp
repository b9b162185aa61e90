#pragma once
/// @file calibration_board.hpp
/// A planar chessboard as the simulated stereo laparoscope sees it: images for calibrating the
/// cameras, with the true intrinsics and baseline to check the calibration against.

#include "endoscan/sim/camera_model.hpp"
#include "endoscan/sim/geometry.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace endoscan::sim {

/// The printed board. Defaults: OpenCV's 9x6 inner corners, 3 mm squares (a board that fits
/// the laparoscope's field at 50 mm), a white margin one square wide around the squares (the
/// detector needs a light border).
///
/// Board frame: origin at the first inner corner (top-left as printed), x along a row of
/// corners, y down the columns, z = x cross y into the board; inner corner (col, row) is at
/// (col, row, 0) * square_mm, OpenCV's calibration object points in the detector's order.
struct ChessboardConfig {
  int inner_cols = 9;
  int inner_rows = 6;
  double square_mm = 3.0;
  double margin_squares = 1.0;
};

/// How the board looks. Defaults: matte black and white print, a mid-dark background, 4x4
/// supersampling per pixel (box-filtered, i.e. the anti-aliasing a real sensor's pixel does),
/// Gaussian sensor noise of 1 grey level.
struct ChessboardRenderConfig {
  int supersample = 4;
  double black_grey = 30.0;
  double white_grey = 220.0;
  double background_grey = 70.0;
  double noise_sigma_grey = 1.0;
};

/// Inner corners in the board frame (metres), row by row, as the detector orders them.
std::vector<Vec3> chessboard_corners_m(const ChessboardConfig& board);

/// Renders one camera's raw (distorted) view of the board by ray casting: the undistorted ray
/// of every pixel corner is computed once (CameraModel::back_project) and kept; per frame each
/// pixel's supersamples interpolate those rays bilinearly (the lens map is smooth at this
/// scale), intersect them with the board plane and shade the square they hit; pixels whose
/// four corners hit the same square are not supersampled (edges are straight). Immutable
/// after construction, so render() may run on several threads.
class ChessboardRenderer {
 public:
  /// Throws std::invalid_argument naming the field on a bad board or render config.
  ChessboardRenderer(const CameraModel& camera, const ChessboardConfig& board,
                     const ChessboardRenderConfig& config = {});

  /// CV_8UC1 view of the board at T_camera_board; `seed` drives the sensor noise.
  cv::Mat render_gray(const Pose& T_camera_board, std::uint32_t seed) const;
  /// The same, as bgr8 (what a camera driver publishes).
  cv::Mat render_bgr(const Pose& T_camera_board, std::uint32_t seed) const;
  /// True when the whole board, margin included, projects inside the image, margin_px clear.
  bool board_in_view(const Pose& T_camera_board, double margin_px) const;

 private:
  static constexpr int kBackgroundCell = -1;
  static constexpr int kMarginCell = -2;
  static constexpr int kCellStride = 4096;  ///< cell code = column * stride + row
  /// Which part of the board a ray (board frame, from origin_board) hits.
  int cell(const Eigen::Vector3d& ray_board, const Eigen::Vector3d& origin_board) const;
  double grey(int cell_code) const;
  /// Mean grey of the pixel whose corner rays are top[0], top[1], bottom[0], bottom[1] and
  /// whose corners hit the cells top_cells[0..1], bottom_cells[0..1].
  double pixel_grey(const Eigen::Vector3d* top, const Eigen::Vector3d* bottom,
                    const int* top_cells, const int* bottom_cells,
                    const Eigen::Vector3d& origin_board) const;

  CameraModel camera_;
  ChessboardConfig board_;
  ChessboardRenderConfig config_;
  std::vector<Eigen::Vector3d> corner_rays_;  ///< (w + 1) x (h + 1) rays (z = 1) at pixel corners
};

/// True when the whole board, margin included, projects inside `camera`'s image, margin_px
/// clear of its border.
bool chessboard_in_view(const CameraModel& camera, const ChessboardConfig& board,
                        const Pose& T_camera_board, double margin_px);

/// How to pose the board for a calibration set. Defaults: 50-120 mm from the left lens,
/// tilted up to 40 degrees about a random in-plane axis, turned up to 20 degrees about its
/// normal (small enough that the corner order stays unambiguous), anywhere in the image as
/// long as the whole board is seen by both cameras, 8 px clear of the image border.
struct CalibrationPoseConfig {
  int views = 15;
  double min_distance_m = 0.05;
  double max_distance_m = 0.12;
  double max_tilt_deg = 40.0;
  double max_roll_deg = 20.0;
  double margin_px = 8.0;
  std::uint32_t seed = 11;
  int max_attempts = 20000;
};

/// `views` poses T_left_board (left camera frame), each seen whole by both cameras. Throws
/// std::invalid_argument on a bad config or std::runtime_error when no such pose is found
/// (board too large for the distance range).
std::vector<Pose> make_calibration_poses(const StereoCamera& camera, const ChessboardConfig& board,
                                         const CalibrationPoseConfig& config = {});

/// What `endoscan sim calibration-images` writes.
struct CalibrationSetOptions {
  std::string out_dir;
  ChessboardConfig board;
  ChessboardRenderConfig render;
  CalibrationPoseConfig poses;
  StereoCameraConfig camera;  ///< default: the simulator's default stereo laparoscope
};

/// Writes out_dir/left01.png.., right01.png.. (bgr8) and truth.yaml (true intrinsics of both
/// cameras, baseline, board and each view's T_left_board). Throws std::runtime_error naming
/// the file when something cannot be written.
void write_calibration_set(const CalibrationSetOptions& options);

}  // namespace endoscan::sim
