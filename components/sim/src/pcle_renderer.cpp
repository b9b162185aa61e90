#include "endoscan/sim/pcle_renderer.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace endoscan::sim {
namespace {

constexpr double kUmPerM = 1e6;
constexpr double kPi = 3.141592653589793;
constexpr double kFwhmToSigma = 1.0 / 2.3548200450309493;
constexpr double kMarchStepM = 2e-4;   // surface search step along the axis (features >> this)
constexpr int kBisections = 48;
constexpr double kMinCosIncidence = 0.1;  // beyond ~84 degrees the tangent-plane map degenerates
constexpr double kMaxGaussianSigmaPx = 4.0;  // larger blurs use three box passes (O(1) per px)

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("PcleRendererConfig." + field + ": " + why);
}

void validate(const PcleRendererConfig& c) {
  require(c.fov_um > 1.0 && c.fov_um <= 10000.0, "fov_um", "must be in (1, 10000]");
  require(c.width_px >= 16 && c.width_px <= 4096, "width_px", "must be in [16, 4096]");
  require(c.height_px >= 16 && c.height_px <= 4096, "height_px", "must be in [16, 4096]");
  require(c.frame_rate_hz > 0.0 && c.frame_rate_hz <= 10000.0, "frame_rate_hz", "must be in (0, 10000]");
  require(c.optical_resolution_um >= 0.0 && c.optical_resolution_um < c.fov_um, "optical_resolution_um",
          "must be in [0, fov_um)");
  require(c.depth_of_field_um > 0.0, "depth_of_field_um", "must be > 0");
  require(std::isfinite(c.focus_offset_um) && c.focus_offset_um >= 0.0, "focus_offset_um", "must be >= 0");
  require(c.defocus_blur_per_um >= 0.0 && c.defocus_blur_per_um <= 10.0, "defocus_blur_per_um", "must be in [0, 10]");
  require(c.contact_tolerance_um >= 0.0, "contact_tolerance_um", "must be >= 0");
  require(c.pressure_threshold_um >= 0.0, "pressure_threshold_um", "must be >= 0");
  require(c.pressure_scale_um > 0.0, "pressure_scale_um", "must be > 0");
  require(c.pressure_blur_per_um >= 0.0 && c.pressure_blur_per_um <= 10.0, "pressure_blur_per_um", "must be in [0, 10]");
  require(c.line_exposure_s >= 0.0 && c.line_exposure_s <= 1.0 / c.frame_rate_hz, "line_exposure_s",
          "must be in [0, 1 / frame_rate_hz]");
  require(c.gain_dn > 0.0 && c.gain_dn <= 1e5, "gain_dn", "must be in (0, 1e5]");
  require(c.photons_per_dn > 0.0, "photons_per_dn", "must be > 0");
  require(c.read_noise_dn >= 0.0 && c.read_noise_dn <= 100.0, "read_noise_dn", "must be in [0, 100]");
  require(c.dark_offset_dn >= 0.0 && c.dark_offset_dn <= 255.0, "dark_offset_dn", "must be in [0, 255]");
  require(c.supersample >= 1 && c.supersample <= 4, "supersample", "must be in [1, 4]");
  require(c.max_range_mm > 0.0 && c.max_range_mm <= 1000.0, "max_range_mm", "must be in (0, 1000]");
  require(std::isfinite(c.image_rotation_deg) && std::abs(c.image_rotation_deg) <= 180.0, "image_rotation_deg",
          "must be in [-180, 180]");
}

FibreBundleConfig bundle_config(const PcleRendererConfig& c) {
  FibreBundleConfig b = c.bundle;
  b.width_px = c.width_px;
  b.height_px = c.height_px;
  b.disc_diameter_px = c.width_px;  // the field of view is the bundle's image circle
  return b;
}

Eigen::Matrix3d rotation_about_z(double deg) {
  return Eigen::AngleAxisd(deg * kPi / 180.0, Vec3::UnitZ()).toRotationMatrix();
}

void validate_pose(const Pose& T) {
  const Eigen::Matrix3d R = T.linear();
  if (!T.matrix().allFinite()) throw std::invalid_argument("PcleRenderer: pose is not finite");
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6) {
    throw std::invalid_argument("PcleRenderer: pose rotation is not orthonormal");
  }
}

/// Quantiles of the standard normal at (k + 0.5) / n, by bisection on erfc.
template <std::size_t N>
void fill_normal_quantiles(std::array<float, N>& table) {
  for (std::size_t k = 0; k < N; ++k) {
    const double p = (static_cast<double>(k) + 0.5) / static_cast<double>(N);
    double low = -10.0, high = 10.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (low + high);
      (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? low : high) = mid;
    }
    table[k] = static_cast<float>(0.5 * (low + high));
  }
}

/// Gaussian blur, or three box passes (same variance) when the kernel would be long.
void blur(cv::Mat& image, double sigma_px) {
  if (sigma_px < 0.2) return;
  if (sigma_px <= kMaxGaussianSigmaPx) {
    cv::GaussianBlur(image, image, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REFLECT);
    return;
  }
  const int width = std::max(3, static_cast<int>(std::lround(std::sqrt(4.0 * sigma_px * sigma_px + 1.0))) | 1);
  for (int i = 0; i < 3; ++i) cv::blur(image, image, cv::Size(width, width), cv::Point(-1, -1), cv::BORDER_REFLECT);
}

/// A box of length `length` (>= 1) with fractional end taps, centred.
cv::Mat box_kernel(double length) {
  const int half = static_cast<int>(std::ceil(0.5 * (length - 1.0)));
  cv::Mat k(1, 2 * half + 1, CV_32F);
  for (int i = -half; i <= half; ++i) {
    const double covered = std::clamp(0.5 * length - (std::abs(i) - 0.5), 0.0, 1.0);
    k.at<float>(0, i + half) = static_cast<float>(covered);
  }
  return k / cv::sum(k)[0];
}

/// Smears `image` along `direction_px` by rotating the motion onto the x axis, a 1D box
/// there and rotating back (both about the centre; the bundle disc stays inside).
void smear(cv::Mat& image, const cv::Vec2d& direction_px) {
  const double length = std::hypot(direction_px[0], direction_px[1]);
  const double c = direction_px[0] / length, s = direction_px[1] / length;
  const cv::Point2d centre(0.5 * (image.cols - 1), 0.5 * (image.rows - 1));
  auto rotation = [&](double cs, double sn) {
    return cv::Mat(cv::Matx23d(cs, -sn, centre.x - cs * centre.x + sn * centre.y, sn, cs,
                               centre.y - sn * centre.x - cs * centre.y));
  };
  cv::Mat aligned;
  cv::warpAffine(image, aligned, rotation(c, s), image.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT);
  cv::sepFilter2D(aligned, aligned, CV_32F, box_kernel(length), cv::Mat::ones(1, 1, CV_32F),
                  cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  cv::warpAffine(aligned, image, rotation(c, -s), image.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT);
}

}  // namespace

PcleRenderer::PcleRenderer(const PcleRendererConfig& config, const Surface& surface,
                           const MicroTexture& texture)
    : config_((validate(config), config)),
      surface_(surface),
      texture_(texture),
      bundle_(bundle_config(config)),
      pixel_um_(config.fov_um / config.width_px),
      R_tip_image_(rotation_about_z(config.image_rotation_deg)) {
  fill_normal_quantiles(normal_quantiles_);
}

ProbeContact PcleRenderer::contact(const Pose& T_tissue_tip) const {
  validate_pose(T_tissue_tip);
  const Vec3 origin = T_tissue_tip.translation();
  const Vec3 axis = T_tissue_tip.linear().col(2);
  const std::optional<double> t = axis_hit_m(origin, axis);
  ProbeContact result;
  if (!t) return result;
  const Vec3 hit = origin + *t * axis;
  if (!surface_.contains(hit.x(), hit.y())) return result;
  result.surface_found = true;
  result.distance_um = *t * kUmPerM;
  result.in_contact = result.distance_um <= config_.contact_tolerance_um;
  result.point_tissue = hit;
  result.normal_tissue = surface_.normal(hit.x(), hit.y());
  result.incidence_rad = std::acos(std::clamp(-axis.dot(result.normal_tissue), -1.0, 1.0));
  return result;
}

// Signed distance along the axis to the nearest surface crossing: outside the tissue look
// ahead, inside (pressed) look back. March, then bisect the bracketing step.
std::optional<double> PcleRenderer::axis_hit_m(const Vec3& origin, const Vec3& axis) const {
  auto outside = [&](double t) {
    const Vec3 p = origin + t * axis;
    return p.z() >= surface_.height(p.x(), p.y());
  };
  const double direction = outside(0.0) ? 1.0 : -1.0;
  const bool start_outside = direction > 0.0;
  const double range = config_.max_range_mm * 1e-3;
  double previous = 0.0;
  const auto steps = static_cast<int>(std::ceil(range / kMarchStepM));
  for (int step = 1; step <= steps; ++step) {
    const double now = std::min(step * kMarchStepM, range);
    if (outside(direction * now) == start_outside) {
      previous = now;
      continue;
    }
    double low = previous, high = now;
    for (int i = 0; i < kBisections; ++i) {
      const double mid = 0.5 * (low + high);
      (outside(direction * mid) == start_outside ? low : high) = mid;
    }
    return direction * high;
  }
  return std::nullopt;
}

std::optional<PcleFrameGeometry> PcleRenderer::geometry(const Pose& T_tissue_tip,
                                                        const Vec3& velocity_tissue_mps) const {
  if (!velocity_tissue_mps.allFinite()) throw std::invalid_argument("PcleRenderer: velocity is not finite");
  PcleFrameGeometry g;
  g.contact = contact(T_tissue_tip);
  const Vec3& n = g.contact.normal_tissue;
  // The frame's axes: columns along R.col(0), rows along R.col(1); z is the probe axis either way.
  const Eigen::Matrix3d R = T_tissue_tip.linear() * R_tip_image_;
  const double zn = R.col(2).dot(n);
  if (!g.contact.surface_found || -zn < kMinCosIncidence) return std::nullopt;
  // Pixel steps on the image plane, projected along z_D onto the tangent plane (um).
  const Vec3 step_col = pixel_um_ * (R.col(0) - R.col(0).dot(n) / zn * R.col(2));
  const Vec3 step_row = pixel_um_ * (R.col(1) - R.col(1).dot(n) / zn * R.col(2));
  const double c0 = -0.5 * (config_.width_px - 1), r0 = -0.5 * (config_.height_px - 1);
  const Vec3 hit_um = g.contact.point_tissue * kUmPerM;
  g.map.d_col_um = step_col.head<2>();
  g.map.d_row_um = step_row.head<2>();
  g.map.origin_um = hit_um.head<2>() + c0 * g.map.d_col_um + r0 * g.map.d_row_um;
  g.distance_d_col_um = -pixel_um_ * R.col(0).dot(n) / zn;
  g.distance_d_row_um = -pixel_um_ * R.col(1).dot(n) / zn;
  g.distance_origin_um = g.contact.distance_um + c0 * g.distance_d_col_um + r0 * g.distance_d_row_um;
  if (config_.line_scan_skew && velocity_tissue_mps.squaredNorm() > 0.0) {
    apply_line_scan(velocity_tissue_mps * kUmPerM, R.col(2), g);
  }
  return g;
}

// Row r is exposed ((r + 0.5) / H - 0.5) frame periods after the midpoint: by then the tip
// has moved, the axis hit has slid along the tangent plane and the distance has changed.
void PcleRenderer::apply_line_scan(const Vec3& v_um, const Vec3& axis, PcleFrameGeometry& g) const {
  const Vec3& n = g.contact.normal_tissue;
  const double zn = axis.dot(n);
  const double row_s = 1.0 / (config_.frame_rate_hz * config_.height_px);
  const double first_row_s = (0.5 - 0.5 * config_.height_px) * row_s;
  const Vec3 slide_um = v_um - v_um.dot(n) / zn * axis;
  const double approach_um = -v_um.dot(n) / zn;
  g.map.d_row_um += slide_um.head<2>() * row_s;
  g.map.origin_um += slide_um.head<2>() * first_row_s;
  g.distance_d_row_um += approach_um * row_s;
  g.distance_origin_um += approach_um * first_row_s;
}

cv::Vec2d PcleRenderer::smear_px(const PcleFrameGeometry& g, const Vec3& velocity_tissue_mps,
                                 const Pose& T_tissue_tip) const {
  if (config_.line_exposure_s <= 0.0 || velocity_tissue_mps.squaredNorm() == 0.0) return {0.0, 0.0};
  const Vec3& n = g.contact.normal_tissue;
  const Vec3 z = T_tissue_tip.linear().col(2);
  const Vec3 v_um = velocity_tissue_mps * kUmPerM;
  // How far the imaged tissue slides during one line's exposure, in frame pixels (a smear is
  // symmetric, so its sign does not matter).
  const Eigen::Vector2d slide_um = (v_um - v_um.dot(n) / z.dot(n) * z).head<2>() * config_.line_exposure_s;
  Eigen::Matrix2d J;
  J << g.map.d_col_um, g.map.d_row_um;
  const Eigen::Vector2d px = J.inverse() * slide_um;
  return {px.x(), px.y()};
}

void PcleRenderer::sample_texture(const PcleFrameGeometry& g, const cv::Vec2d& smear_px, cv::Mat& out) {
  const double length = std::hypot(smear_px[0], smear_px[1]);
  const int margin = length >= 0.5 ? static_cast<int>(std::ceil(0.5 * length)) + 2 : 0;
  const int ss = config_.supersample;
  const cv::Size padded(config_.width_px + 2 * margin, config_.height_px + 2 * margin);
  PixelToTissue fine = g.map;
  const double start = -margin - 0.5 + 0.5 / ss;  // first sub-sample centre, in frame pixels
  fine.origin_um = g.map.at(start, start);
  fine.d_col_um /= ss;
  fine.d_row_um /= ss;
  if (ss == 1) {
    texture_.render(fine, padded, texture_buffer_);
  } else {
    texture_.render(fine, cv::Size(padded.width * ss, padded.height * ss), fine_buffer_);
    cv::resize(fine_buffer_, texture_buffer_, padded, 0, 0, cv::INTER_AREA);
  }
  if (margin > 0) smear(texture_buffer_, smear_px);
  texture_buffer_(cv::Rect(margin, margin, config_.width_px, config_.height_px)).copyTo(out);
}

void PcleRenderer::apply_optics(const PcleFrameGeometry& g, cv::Mat& signal) const {
  const double d = g.contact.distance_um;
  const double defocus_um = std::abs(std::max(d, 0.0) - config_.focus_offset_um);
  const double excess_um = std::max(0.0, -d - config_.pressure_threshold_um);
  const double fwhm_um = std::sqrt(std::pow(config_.optical_resolution_um, 2) +
                                   std::pow(config_.defocus_blur_per_um * defocus_um, 2) +
                                   std::pow(config_.pressure_blur_per_um * excess_um, 2));
  blur(signal, fwhm_um * kFwhmToSigma / pixel_um_);
  if (excess_um > 0.0) {
    // Squeezed tissue: the stain is pushed out and the texture flattens toward its mean.
    const double keep = std::exp(-excess_um / config_.pressure_scale_um);
    const double mean = cv::mean(signal, bundle_.disc_mask())[0];
    signal.convertTo(signal, CV_32F, keep, (1.0 - keep) * mean);
  }
  const double half_dof = 0.5 * config_.depth_of_field_um;
  for (int r = 0; r < signal.rows; ++r) {
    float* row = signal.ptr<float>(r);
    for (int c = 0; c < signal.cols; ++c) {
      // The tissue conforms to the tip face: a pressed pixel sees the surface at the face.
      const double dist = std::max(0.0, g.distance_origin_um + c * g.distance_d_col_um + r * g.distance_d_row_um);
      const double x = (dist - config_.focus_offset_um) / half_dof;
      row[c] = static_cast<float>(row[c] * config_.gain_dn / (1.0 + x * x));
    }
  }
}

namespace {
// Beyond this many half depths of field the Lorentzian axial response is below 0.1 %: under
// 0.2 DN at the default gain, far below the read noise.
constexpr double kDarkHalfDepths = 31.6;

// The smallest tip-to-surface distance over the frame (the distance is affine in the pixel).
double nearest_distance_um(const PcleFrameGeometry& g, int width_px, int height_px) {
  const double right = (width_px - 1) * g.distance_d_col_um;
  const double down = (height_px - 1) * g.distance_d_row_um;
  return g.distance_origin_um + std::min(0.0, right) + std::min(0.0, down);
}
}  // namespace

void PcleRenderer::render_signal(const Pose& T_tissue_tip, const Vec3& velocity_tissue_mps, cv::Mat& signal) {
  const std::optional<PcleFrameGeometry> g = geometry(T_tissue_tip, velocity_tissue_mps);
  const double dark_um = config_.focus_offset_um + kDarkHalfDepths * 0.5 * config_.depth_of_field_um;
  // Out of contact the optics pass no light: skip sampling and blurring a texture nobody sees.
  if (!g || nearest_distance_um(*g, config_.width_px, config_.height_px) > dark_um) {
    signal = cv::Mat::zeros(config_.height_px, config_.width_px, CV_32F);
    return;
  }
  sample_texture(*g, smear_px(*g, velocity_tissue_mps, T_tissue_tip), signal);
  apply_optics(*g, signal);
}

void PcleRenderer::add_noise(const cv::Mat& signal, std::uint64_t frame_index, cv::Mat& frame) const {
  std::seed_seq seq{config_.seed, static_cast<std::uint32_t>(frame_index),
                    static_cast<std::uint32_t>(frame_index >> 32)};
  std::mt19937 rng(seq);
  frame.create(signal.size(), CV_8UC1);
  const cv::Mat& response = bundle_.response();
  const double read_var = config_.read_noise_dn * config_.read_noise_dn;
  const double inv_photons = 1.0 / config_.photons_per_dn;
  for (int r = 0; r < signal.rows; ++r) {
    const float* s = signal.ptr<float>(r);
    const float* q = response.ptr<float>(r);
    std::uint8_t* out = frame.ptr<std::uint8_t>(r);
    for (int c = 0; c < signal.cols; c += 2) {
      const std::uint32_t bits = rng();  // two 12-bit normal quantiles per draw
      for (int k = 0; k < 2 && c + k < signal.cols; ++k) {
        const double mean = std::max(0.0, static_cast<double>(s[c + k]) * q[c + k]);
        const float z = normal_quantiles_[(bits >> (16 * k)) & 0xfffu];
        const double v = config_.dark_offset_dn + mean + std::sqrt(mean * inv_photons + read_var) * z;
        out[c + k] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
    }
  }
}

void PcleRenderer::render(const Pose& T_tissue_tip, const Vec3& velocity_tissue_mps,
                          std::uint64_t frame_index, cv::Mat& frame) {
  render_signal(T_tissue_tip, velocity_tissue_mps, signal_buffer_);
  add_noise(signal_buffer_, frame_index, frame);
}

cv::Mat PcleRenderer::render(const Pose& T_tissue_tip, const Vec3& velocity_tissue_mps,
                             std::uint64_t frame_index) {
  cv::Mat frame;
  render(T_tissue_tip, velocity_tissue_mps, frame_index, frame);
  return frame;
}

}  // namespace endoscan::sim
