#include "endoscan/sim/camera_model.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace endoscan::sim {
namespace {
constexpr int kNewtonIterations = 30;
constexpr double kNewtonTolerance = 1e-15;  // normalised units: ~1e-12 px, far below any use
// The radial map must be monotonic this far beyond the image corner's radius, so that the
// padded ideal image the renderer draws (a few percent wider) undistorts unambiguously too.
constexpr double kMonotonicMargin = 1.5;
constexpr int kMonotonicSamples = 2000;

void require(bool ok, const std::string& field, const std::string& reason) {
  if (!ok) throw std::invalid_argument("camera model: " + field + ": " + reason);
}

void validate_intrinsics(const CameraModelConfig& c) {
  require(c.width_px > 0 && c.width_px <= 16384, "width_px", "must be in 1..16384");
  require(c.height_px > 0 && c.height_px <= 16384, "height_px", "must be in 1..16384");
  require(std::isfinite(c.fx_px) && c.fx_px > 0.0, "fx_px", "must be finite and > 0");
  require(std::isfinite(c.fy_px) && c.fy_px > 0.0, "fy_px", "must be finite and > 0");
  require(std::isfinite(c.cx_px), "cx_px", "must be finite");
  require(std::isfinite(c.cy_px), "cy_px", "must be finite");
  const std::array<std::pair<double, const char*>, 5> terms{
      {{c.k1, "k1"}, {c.k2, "k2"}, {c.p1, "p1"}, {c.p2, "p2"}, {c.k3, "k3"}}};
  for (const auto& [value, name] : terms) {
    require(std::isfinite(value) && std::abs(value) < 10.0, name, "must be finite, |.| < 10");
  }
}

void validate_monotonic(const CameraModelConfig& c) {
  const double corner_x = std::max(c.cx_px, c.width_px - 1 - c.cx_px) / c.fx_px;
  const double corner_y = std::max(c.cy_px, c.height_px - 1 - c.cy_px) / c.fy_px;
  const double r_max = kMonotonicMargin * std::hypot(corner_x, corner_y);
  for (int i = 0; i <= kMonotonicSamples; ++i) {
    const double r2 = std::pow(r_max * i / kMonotonicSamples, 2);
    // d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)]
    const double slope = 1.0 + 3.0 * c.k1 * r2 + 5.0 * c.k2 * r2 * r2 + 7.0 * c.k3 * r2 * r2 * r2;
    require(slope > 0.05, "k1/k2/k3", "radial distortion folds the image over inside the view");
  }
}
}  // namespace

CameraModel::CameraModel(const CameraModelConfig& config) : config_(config) {
  validate_intrinsics(config_);
  validate_monotonic(config_);
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& n) const {
  const double x = n.x();
  const double y = n.y();
  const double r2 = x * x + y * y;
  const double radial =
      1.0 + r2 * (config_.k1 + r2 * (config_.k2 + r2 * config_.k3));
  return {x * radial + 2.0 * config_.p1 * x * y + config_.p2 * (r2 + 2.0 * x * x),
          y * radial + config_.p1 * (r2 + 2.0 * y * y) + 2.0 * config_.p2 * x * y};
}

Eigen::Matrix2d CameraModel::distortion_jacobian(const Eigen::Vector2d& n) const {
  const double x = n.x();
  const double y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (config_.k1 + r2 * (config_.k2 + r2 * config_.k3));
  // g = d(radial)/d(r2); d(radial)/dx = 2 g x.
  const double g = config_.k1 + r2 * (2.0 * config_.k2 + 3.0 * r2 * config_.k3);
  const double p1 = config_.p1;
  const double p2 = config_.p2;
  Eigen::Matrix2d j;
  j << radial + 2.0 * g * x * x + 2.0 * p1 * y + 6.0 * p2 * x,
      2.0 * g * x * y + 2.0 * p1 * x + 2.0 * p2 * y,
      2.0 * g * x * y + 2.0 * p1 * x + 2.0 * p2 * y,
      radial + 2.0 * g * y * y + 6.0 * p1 * y + 2.0 * p2 * x;
  return j;
}

Eigen::Vector2d CameraModel::undistort(const Eigen::Vector2d& distorted) const {
  Eigen::Vector2d n = distorted;
  for (int i = 0; i < kNewtonIterations; ++i) {
    const Eigen::Vector2d step =
        distortion_jacobian(n).partialPivLu().solve(distort(n) - distorted);
    n -= step;
    if (step.squaredNorm() < kNewtonTolerance * kNewtonTolerance) break;
  }
  return n;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Vec3& p) const {
  if (!(p.z() > 0.0) || !p.allFinite()) return std::nullopt;
  const Eigen::Vector2d d = distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return Eigen::Vector2d(config_.fx_px * d.x() + config_.cx_px,
                         config_.fy_px * d.y() + config_.cy_px);
}

Vec3 CameraModel::back_project(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - config_.cx_px) / config_.fx_px,
                                  (pixel.y() - config_.cy_px) / config_.fy_px);
  const Eigen::Vector2d n = undistort(distorted);
  return Vec3(n.x(), n.y(), 1.0).normalized();
}

bool CameraModel::in_image(const Eigen::Vector2d& pixel) const {
  // Pixel centres are integers, so the image spans [-0.5, size - 0.5).
  return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < config_.width_px - 0.5 &&
         pixel.y() < config_.height_px - 0.5;
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << config_.fx_px, 0.0, config_.cx_px, 0.0, config_.fy_px, config_.cy_px, 0.0, 0.0, 1.0;
  return k;
}

std::array<double, 5> CameraModel::distortion() const {
  return {config_.k1, config_.k2, config_.p1, config_.p2, config_.k3};
}

namespace {
CameraInfo camera_info(const CameraModel& camera, const Eigen::Matrix3d& k_rect, double tx) {
  CameraInfo info;
  info.width = static_cast<std::uint32_t>(camera.width_px());
  info.height = static_cast<std::uint32_t>(camera.height_px());
  const auto dist = camera.distortion();
  info.d.assign(dist.begin(), dist.end());
  const Eigen::Matrix3d k = camera.K();
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) {
      info.k[3 * row + col] = k(row, col);
      info.r[3 * row + col] = row == col ? 1.0 : 0.0;
      info.p[4 * row + col] = k_rect(row, col);
    }
  }
  info.p[3] = tx;
  return info;
}
}  // namespace

StereoCamera make_stereo_camera(const StereoCameraConfig& config) {
  require(std::isfinite(config.baseline_m) && config.baseline_m > 0.0 && config.baseline_m < 0.1,
          "baseline_m", "must be in (0, 0.1) m");
  StereoCamera pair{CameraModel(config.left), CameraModel(config.right), config.baseline_m,
                    Pose::Identity(), {}, {}};
  pair.T_left_right.translation() = Vec3(config.baseline_m, 0.0, 0.0);
  const Eigen::Matrix3d k_rect = pair.left.K();
  pair.left_info = camera_info(pair.left, k_rect, 0.0);
  pair.right_info = camera_info(pair.right, k_rect, -k_rect(0, 0) * config.baseline_m);
  return pair;
}

namespace {
template <typename Range>
std::string yaml_matrix(const std::string& key, int rows, int cols, const Range& values) {
  std::ostringstream out;
  out.precision(12);
  out << key << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: [";
  for (std::size_t i = 0; i < values.size(); ++i) out << (i ? ", " : "") << values[i];
  out << "]\n";
  return out.str();
}
}  // namespace

std::string camera_calibration_yaml(const CameraInfo& info, const std::string& camera_name) {
  std::ostringstream out;
  out << "image_width: " << info.width << "\nimage_height: " << info.height
      << "\ncamera_name: " << camera_name << "\n"
      << yaml_matrix("camera_matrix", 3, 3, info.k)
      << "distortion_model: " << info.distortion_model << "\n"
      << yaml_matrix("distortion_coefficients", 1, static_cast<int>(info.d.size()), info.d)
      << yaml_matrix("rectification_matrix", 3, 3, info.r)
      << yaml_matrix("projection_matrix", 3, 4, info.p);
  return out.str();
}

}  // namespace endoscan::sim
