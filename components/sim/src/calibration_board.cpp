#include "endoscan/sim/calibration_board.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

void require(bool ok, const std::string& field, const std::string& reason) {
  if (!ok) throw std::invalid_argument("calibration board: " + field + ": " + reason);
}

void validate(const ChessboardConfig& board, const ChessboardRenderConfig& config) {
  require(board.inner_cols >= 2 && board.inner_cols <= 100, "inner_cols", "must be in 2..100");
  require(board.inner_rows >= 2 && board.inner_rows <= 100, "inner_rows", "must be in 2..100");
  require(std::isfinite(board.square_mm) && board.square_mm > 0.0, "square_mm", "must be > 0");
  require(std::isfinite(board.margin_squares) && board.margin_squares >= 0.0, "margin_squares",
          "must be >= 0");
  require(config.supersample >= 1 && config.supersample <= 16, "supersample", "must be in 1..16");
  require(config.noise_sigma_grey >= 0.0, "noise_sigma_grey", "must be >= 0");
}

/// The board's outline (margin included) in the board frame, corners first then edge points.
std::vector<Vec3> outline_m(const ChessboardConfig& board) {
  const double s = board.square_mm * 1e-3;
  const double pad = s * (1.0 + board.margin_squares);
  const double x0 = -pad;
  const double y0 = -pad;
  const double x1 = (board.inner_cols - 1) * s + pad;
  const double y1 = (board.inner_rows - 1) * s + pad;
  std::vector<Vec3> points;
  constexpr int kSteps = 12;  // edges curve under distortion: check points along them too
  for (int i = 0; i <= kSteps; ++i) {
    const double a = static_cast<double>(i) / kSteps;
    points.emplace_back(x0 + a * (x1 - x0), y0, 0.0);
    points.emplace_back(x0 + a * (x1 - x0), y1, 0.0);
    points.emplace_back(x0, y0 + a * (y1 - y0), 0.0);
    points.emplace_back(x1, y0 + a * (y1 - y0), 0.0);
  }
  return points;
}

Eigen::Vector3d bilinear(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c, const Eigen::Vector3d& d, double fx,
                         double fy) {
  return (1.0 - fy) * ((1.0 - fx) * a + fx * b) + fy * ((1.0 - fx) * c + fx * d);
}

/// The ideal normalised point whose plumb_bob distortion is (xd, yd): Newton's method from
/// (x, y), the previous pixel's answer, so that one or two steps converge (the renderer's set-up
/// undistorts ~400k points per camera, which CameraModel::back_project's cold start makes slow
/// in sanitizer builds). Same model as CameraModel::distort(); the test checks the agreement.
void undistort_from(const CameraModelConfig& c, double xd, double yd, double* x, double* y) {
  for (int iteration = 0; iteration < 20; ++iteration) {
    const double px = *x;
    const double py = *y;
    const double r2 = px * px + py * py;
    const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
    const double dradial = c.k1 + r2 * (2.0 * c.k2 + 3.0 * r2 * c.k3);  // d radial / d r2
    const double fx = px * radial + 2.0 * c.p1 * px * py + c.p2 * (r2 + 2.0 * px * px) - xd;
    const double fy = py * radial + c.p1 * (r2 + 2.0 * py * py) + 2.0 * c.p2 * px * py - yd;
    const double j00 = radial + 2.0 * px * px * dradial + 2.0 * c.p1 * py + 6.0 * c.p2 * px;
    const double j01 = 2.0 * px * py * dradial + 2.0 * c.p1 * px + 2.0 * c.p2 * py;
    const double j10 = 2.0 * px * py * dradial + 2.0 * c.p1 * px + 2.0 * c.p2 * py;
    const double j11 = radial + 2.0 * py * py * dradial + 6.0 * c.p1 * py + 2.0 * c.p2 * px;
    const double det = j00 * j11 - j01 * j10;
    const double dx = (j11 * fx - j01 * fy) / det;
    const double dy = (j00 * fy - j10 * fx) / det;
    *x = px - dx;
    *y = py - dy;
    if (dx * dx + dy * dy < 1e-30) return;
  }
}

Pose random_pose(const StereoCamera& camera, const ChessboardConfig& board,
                 const CalibrationPoseConfig& config, std::mt19937* rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double distance_m =
      config.min_distance_m + unit(*rng) * (config.max_distance_m - config.min_distance_m);
  const double tilt_rad = unit(*rng) * config.max_tilt_deg * kPi / 180.0;
  const double axis_rad = unit(*rng) * 2.0 * kPi;
  const double roll_rad = (2.0 * unit(*rng) - 1.0) * config.max_roll_deg * kPi / 180.0;
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(tilt_rad, Vec3(std::cos(axis_rad), std::sin(axis_rad), 0.0)) *
       Eigen::AngleAxisd(roll_rad, Vec3::UnitZ()))
          .toRotationMatrix();
  const Eigen::Vector2d pixel(unit(*rng) * camera.left.width_px(),
                              unit(*rng) * camera.left.height_px());
  const Vec3 ray = camera.left.back_project(pixel);
  const Vec3 centre_camera = ray * (distance_m / ray.z());
  const double s = board.square_mm * 1e-3;
  const Vec3 centre_board(0.5 * (board.inner_cols - 1) * s, 0.5 * (board.inner_rows - 1) * s, 0.0);
  Pose pose = Pose::Identity();
  pose.linear() = rotation;
  pose.translation() = centre_camera - rotation * centre_board;
  return pose;
}

void write_matrix(YAML::Emitter& out, const char* key, const Eigen::MatrixXd& m) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) out << m(r, c);
  }
  out << YAML::EndSeq;
}

void write_camera_truth(YAML::Emitter& out, const char* key, const CameraModelConfig& c) {
  out << YAML::Key << key << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "width_px" << YAML::Value << c.width_px;
  out << YAML::Key << "height_px" << YAML::Value << c.height_px;
  out << YAML::Key << "fx_px" << YAML::Value << c.fx_px;
  out << YAML::Key << "fy_px" << YAML::Value << c.fy_px;
  out << YAML::Key << "cx_px" << YAML::Value << c.cx_px;
  out << YAML::Key << "cy_px" << YAML::Value << c.cy_px;
  out << YAML::Key << "distortion_coefficients" << YAML::Value << YAML::Flow << YAML::BeginSeq
      << c.k1 << c.k2 << c.p1 << c.p2 << c.k3 << YAML::EndSeq;
  out << YAML::EndMap;
}

void write_truth(const CalibrationSetOptions& options, const std::vector<Pose>& poses,
                 const std::string& path) {
  YAML::Emitter out;
  out.SetDoublePrecision(15);  // exact for decimal inputs, without 0.0050000000000000001
  out << YAML::BeginMap;
  out << YAML::Key << "board" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "inner_corners" << YAML::Value << YAML::Flow << YAML::BeginSeq
      << options.board.inner_cols << options.board.inner_rows << YAML::EndSeq;
  out << YAML::Key << "square_mm" << YAML::Value << options.board.square_mm << YAML::EndMap;
  out << YAML::Key << "baseline_m" << YAML::Value << options.camera.baseline_m;
  write_camera_truth(out, "left", options.camera.left);
  write_camera_truth(out, "right", options.camera.right);
  out << YAML::Key << "views" << YAML::Value << YAML::BeginSeq;
  for (const Pose& pose : poses) {
    out << YAML::BeginMap;
    write_matrix(out, "T_left_board", pose.matrix());
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  std::ofstream file(path);
  file << "# Ground truth of a simulated calibration set (endoscan sim calibration-images)\n"
       << out.c_str() << "\n";
  if (!file) throw std::runtime_error(path + ": cannot write");
}

void write_png(const std::string& path, const cv::Mat& image) {
  if (!cv::imwrite(path, image)) throw std::runtime_error(path + ": cannot write");
}

std::string indexed_name(const char* prefix, std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "%s%02zu.png", prefix, index + 1);
  return name;
}

}  // namespace

std::vector<Vec3> chessboard_corners_m(const ChessboardConfig& board) {
  const double s = board.square_mm * 1e-3;
  std::vector<Vec3> corners;
  for (int row = 0; row < board.inner_rows; ++row) {
    for (int col = 0; col < board.inner_cols; ++col) corners.emplace_back(col * s, row * s, 0.0);
  }
  return corners;
}

ChessboardRenderer::ChessboardRenderer(const CameraModel& camera, const ChessboardConfig& board,
                                       const ChessboardRenderConfig& config)
    : camera_(camera), board_(board), config_(config) {
  validate(board_, config_);
  const int w = camera_.width_px();
  const int h = camera_.height_px();
  corner_rays_.reserve((static_cast<std::size_t>(w) + 1) * (static_cast<std::size_t>(h) + 1));
  const CameraModelConfig& c = camera_.config();
  for (int v = 0; v <= h; ++v) {
    const Vec3 start = camera_.back_project(Eigen::Vector2d(-0.5, v - 0.5));
    double x = start.x() / start.z();
    double y = start.y() / start.z();
    const double yd = (v - 0.5 - c.cy_px) / c.fy_px;
    for (int u = 0; u <= w; ++u) {
      undistort_from(c, (u - 0.5 - c.cx_px) / c.fx_px, yd, &x, &y);
      corner_rays_.emplace_back(x, y, 1.0);
    }
  }
}

int ChessboardRenderer::cell(const Eigen::Vector3d& ray_board,
                             const Eigen::Vector3d& origin_board) const {
  if (std::abs(ray_board.z()) < 1e-12) return kBackgroundCell;
  const double lambda = -origin_board.z() / ray_board.z();
  if (lambda <= 0.0) return kBackgroundCell;
  const double s = board_.square_mm * 1e-3;
  const double x = (origin_board.x() + lambda * ray_board.x()) / s;  // in squares
  const double y = (origin_board.y() + lambda * ray_board.y()) / s;
  const double pad = 1.0 + board_.margin_squares;
  if (x < -pad || y < -pad || x > board_.inner_cols - 1 + pad || y > board_.inner_rows - 1 + pad) {
    return kBackgroundCell;
  }
  if (x < -1.0 || y < -1.0 || x >= board_.inner_cols || y >= board_.inner_rows) return kMarginCell;
  // Squares are numbered from 0 at the top-left one, which spans [-1, 0) squares.
  return static_cast<int>(std::floor(x) + 1.0) * kCellStride + static_cast<int>(std::floor(y) + 1.0);
}

double ChessboardRenderer::grey(int cell_code) const {
  if (cell_code == kBackgroundCell) return config_.background_grey;
  if (cell_code == kMarginCell) return config_.white_grey;
  const int parity = (cell_code / kCellStride + cell_code % kCellStride) % 2;
  return parity == 0 ? config_.black_grey : config_.white_grey;
}

double ChessboardRenderer::pixel_grey(const Eigen::Vector3d* top, const Eigen::Vector3d* bottom,
                                      const int* top_cells, const int* bottom_cells,
                                      const Eigen::Vector3d& origin_board) const {
  // The board's edges are straight lines, so a pixel whose four corners fall in the same cell
  // lies wholly inside it (squares are many pixels wide): supersample only the others.
  const int c = top_cells[0];
  if (c == top_cells[1] && c == bottom_cells[0] && c == bottom_cells[1]) return grey(c);
  const int n = config_.supersample;
  double sum = 0.0;
  for (int sy = 0; sy < n; ++sy) {
    for (int sx = 0; sx < n; ++sx) {
      const Vec3 ray = bilinear(top[0], top[1], bottom[0], bottom[1], (sx + 0.5) / n, (sy + 0.5) / n);
      sum += grey(cell(ray, origin_board));
    }
  }
  return sum / (n * n);
}

cv::Mat ChessboardRenderer::render_gray(const Pose& T_camera_board, std::uint32_t seed) const {
  const int w = camera_.width_px();
  const int h = camera_.height_px();
  const Eigen::Matrix3d R_board_camera = T_camera_board.linear().transpose();
  const Vec3 origin_board = -(R_board_camera * T_camera_board.translation());
  std::vector<Eigen::Vector3d> rays(corner_rays_.size());
  for (std::size_t i = 0; i < rays.size(); ++i) rays[i] = R_board_camera * corner_rays_[i];
  std::vector<int> cells(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) cells[i] = cell(rays[i], origin_board);
  cv::Mat image(h, w, CV_32FC1);
  const std::size_t stride = static_cast<std::size_t>(w) + 1;
  for (int v = 0; v < h; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * stride;
    const Eigen::Vector3d* top = rays.data() + row;
    const int* top_cells = cells.data() + row;
    for (int u = 0; u < w; ++u) {
      image.at<float>(v, u) = static_cast<float>(pixel_grey(
          top + u, top + u + stride, top_cells + u, top_cells + u + stride, origin_board));
    }
  }
  if (config_.noise_sigma_grey > 0.0) {
    cv::Mat noise(h, w, CV_32FC1);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, config_.noise_sigma_grey);
    image += noise;
  }
  cv::Mat gray;
  image.convertTo(gray, CV_8UC1);  // rounds and saturates
  return gray;
}

cv::Mat ChessboardRenderer::render_bgr(const Pose& T_camera_board, std::uint32_t seed) const {
  cv::Mat bgr;
  cv::cvtColor(render_gray(T_camera_board, seed), bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

bool ChessboardRenderer::board_in_view(const Pose& T_camera_board, double margin_px) const {
  return chessboard_in_view(camera_, board_, T_camera_board, margin_px);
}

bool chessboard_in_view(const CameraModel& camera, const ChessboardConfig& board,
                        const Pose& T_camera_board, double margin_px) {
  for (const Vec3& point : outline_m(board)) {
    const auto pixel = camera.project(T_camera_board * point);
    if (!pixel) return false;
    if (pixel->x() < margin_px || pixel->y() < margin_px ||
        pixel->x() > camera.width_px() - 1 - margin_px ||
        pixel->y() > camera.height_px() - 1 - margin_px) {
      return false;
    }
  }
  return true;
}

std::vector<Pose> make_calibration_poses(const StereoCamera& camera, const ChessboardConfig& board,
                                         const CalibrationPoseConfig& config) {
  require(config.views >= 1 && config.views <= 99, "views", "must be in 1..99");
  require(config.min_distance_m > 0.0 && config.max_distance_m >= config.min_distance_m,
          "min_distance_m/max_distance_m", "need 0 < min <= max");
  require(config.max_tilt_deg >= 0.0 && config.max_tilt_deg < 80.0, "max_tilt_deg", "must be in [0, 80)");
  validate(board, ChessboardRenderConfig{});
  const Pose T_right_left = camera.T_left_right.inverse();
  std::mt19937 rng(config.seed);
  std::vector<Pose> poses;
  for (int attempt = 0; attempt < config.max_attempts && static_cast<int>(poses.size()) < config.views;
       ++attempt) {
    const Pose pose = random_pose(camera, board, config, &rng);
    if (chessboard_in_view(camera.left, board, pose, config.margin_px) &&
        chessboard_in_view(camera.right, board, T_right_left * pose, config.margin_px)) {
      poses.push_back(pose);
    }
  }
  if (static_cast<int>(poses.size()) < config.views) {
    throw std::runtime_error("calibration board: found only " + std::to_string(poses.size()) + " of " +
                             std::to_string(config.views) +
                             " poses with the whole board in both views; use a smaller square_mm "
                             "or a larger distance");
  }
  return poses;
}

void write_calibration_set(const CalibrationSetOptions& options) {
  const StereoCamera camera = make_stereo_camera(options.camera);
  const std::vector<Pose> poses = make_calibration_poses(camera, options.board, options.poses);
  std::error_code error;
  std::filesystem::create_directories(options.out_dir, error);
  if (error) throw std::runtime_error(options.out_dir + ": cannot create: " + error.message());
  const ChessboardRenderer left(camera.left, options.board, options.render);
  const ChessboardRenderer right(camera.right, options.board, options.render);
  const Pose T_right_left = camera.T_left_right.inverse();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto seed = static_cast<std::uint32_t>(options.poses.seed + 2 * i);
    write_png(options.out_dir + "/" + indexed_name("left", i), left.render_bgr(poses[i], seed));
    write_png(options.out_dir + "/" + indexed_name("right", i),
              right.render_bgr(T_right_left * poses[i], seed + 1));
  }
  write_truth(options, poses, options.out_dir + "/truth.yaml");
}

}  // namespace endoscan::sim
