// R_D^I from a line scan: the rotation (and scale) between the tip's planned displacements
// and the mosaic's, with a mirror check, and the mosaicker parameter file it goes into.
#include "probe_rotation.hpp"

#include "endoscan/core/text_file.hpp"
#include "endoscan/marker/calibration_yaml.hpp"
#include "endoscan/scan/checks.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

namespace endoscan::cli {
namespace {

using core::Status;
using scan::detail::fixed;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kUmPerM = 1e6;

/// One model's least-squares fit: Rz(theta) F m ~ scale d, F = diag(1, flip_y).
struct ModelFit {
  double theta_rad = 0.0;
  double scale = 0.0;
  double rms_um = 0.0;
};

Eigen::Vector2d mosaic_of(const RotationSample& s, double flip_y) { return {s.mosaic_dx_um, flip_y * s.mosaic_dy_um}; }
Eigen::Vector2d tip_of(const RotationSample& s) { return {s.tip_x_um, s.tip_y_um}; }

// Maximising sum (Rz(theta) m) . d = cos(theta) sum(m . d) + sin(theta) sum(m x d) gives
// theta = atan2(sum cross, sum dot); the scale is then that maximum over sum |d|^2.
ModelFit fit_model(const std::vector<RotationSample>& samples, double flip_y) {
  double dot = 0.0, cross = 0.0, tip_sq = 0.0;
  for (const RotationSample& s : samples) {
    const Eigen::Vector2d m = mosaic_of(s, flip_y), d = tip_of(s);
    dot += m.dot(d);
    cross += m.x() * d.y() - m.y() * d.x();
    tip_sq += d.squaredNorm();
  }
  ModelFit fit;
  fit.theta_rad = std::atan2(cross, dot);
  fit.scale = std::hypot(dot, cross) / tip_sq;
  const Eigen::Rotation2Dd R(fit.theta_rad);
  double residual_sq = 0.0;  // summed per sample: the closed form cancels badly at low noise
  for (const RotationSample& s : samples) residual_sq += (R * mosaic_of(s, flip_y) - fit.scale * tip_of(s)).squaredNorm();
  fit.rms_um = std::sqrt(residual_sq / static_cast<double>(samples.size()));
  return fit;
}

/// Minor over major axis of the tip displacements (0: all along one line).
double motion_spread(const std::vector<RotationSample>& samples) {
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const RotationSample& s : samples) scatter += tip_of(s) * tip_of(s).transpose();
  const Eigen::Vector2d eigen = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvalues();
  return eigen.y() > 0.0 ? std::sqrt(std::max(0.0, eigen.x()) / eigen.y()) : 0.0;
}

Status check_samples(const std::vector<RotationSample>& samples, const RotationFitOptions& o, double* motion_um) {
  if (o.min_samples < 2) return Status::error("fit_image_rotation: min_samples must be >= 2");
  if (static_cast<int>(samples.size()) < o.min_samples) {
    return Status::error("fit_image_rotation: " + std::to_string(samples.size()) + " samples, need at least " +
                         std::to_string(o.min_samples) + "; scan longer or use shorter intervals");
  }
  double tip_sq = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const RotationSample& s = samples[i];
    if (!std::isfinite(s.tip_x_um) || !std::isfinite(s.tip_y_um) || !std::isfinite(s.mosaic_dx_um) ||
        !std::isfinite(s.mosaic_dy_um)) {
      return Status::error("fit_image_rotation: sample " + std::to_string(i) + " is not finite");
    }
    tip_sq += tip_of(s).squaredNorm();
  }
  *motion_um = std::sqrt(tip_sq);
  if (*motion_um < o.min_motion_um) {
    return Status::error("fit_image_rotation: the tip moved " + std::to_string(*motion_um) +
                         " um (root-sum-square), need at least " + std::to_string(o.min_motion_um) +
                         " um; use a longer line scan");
  }
  return Status::ok();
}

std::string probe_rotation_text(const RotationFit& fit, const std::string& created) {
  std::ostringstream out;
  out << "# R_D^I, the pCLE image's rotation about the probe axis z_D, for the mosaicker.\n"
      << "# Written by `endoscan calibrate probe-rotation` on " << created << ".\n"
      << "# Fit: " << fit.samples << " samples over " << fixed(fit.motion_um, 1) << " um of tip motion; scale |I|/|D| "
      << fixed(fit.scale, 4) << ", rms residual " << fixed(fit.rms_residual_um, 3) << " um.\n";
  if (fit.mirror_tested) {
    out << "# Mirror fit (mosaic y flipped): " << fixed(fit.mirror_rotation_deg, 3) << " deg, rms residual "
        << fixed(fit.mirror_rms_residual_um, 3) << " um: rejected.\n";
  } else {
    out << "# Mirror not tested: the tip moved along one line only.\n";
  }
  out.precision(std::numeric_limits<double>::max_digits10);
  out << "mosaicker:\n  ros__parameters:\n    image_rotation_deg: " << fit.image_rotation_deg << "\n";
  return out.str();
}

/// The planned tip displacement from t0 to t1 (node clock, ns), um in the tip frame at t0.
Eigen::Vector2d planned_displacement_um(const scan::TimedPath& path, std::int64_t t0_ns, std::int64_t t1_ns) {
  const Eigen::Isometry3d start = path.sample(t0_ns).pose, end = path.sample(t1_ns).pose;
  const Eigen::Vector3d d = start.linear().transpose() * (end.translation() - start.translation());
  return kUmPerM * d.head<2>();
}

}  // namespace

Status fit_image_rotation(const std::vector<RotationSample>& samples, RotationFit* out,
                          const RotationFitOptions& options) {
  double motion_um = 0.0;
  if (Status s = check_samples(samples, options, &motion_um); !s) return s;
  const ModelFit rotation = fit_model(samples, 1.0);
  if (rotation.scale < options.min_scale) {
    return Status::error("fit_image_rotation: the mosaic moved " + fixed(rotation.scale, 3) +
                         " x the tip's motion; were the frames valid and the probe in contact?");
  }
  const ModelFit mirror = fit_model(samples, -1.0);
  RotationFit fit;
  fit.image_rotation_deg = rotation.theta_rad * kDegPerRad;
  fit.scale = rotation.scale;
  fit.rms_residual_um = rotation.rms_um;
  fit.samples = static_cast<int>(samples.size());
  fit.motion_um = motion_um;
  fit.mirror_tested = motion_spread(samples) >= options.min_spread;
  fit.mirror_rotation_deg = mirror.theta_rad * kDegPerRad;
  fit.mirror_rms_residual_um = mirror.rms_um;
  fit.mirrored = fit.mirror_tested && mirror.rms_um < options.mirror_ratio * rotation.rms_um;
  *out = fit;
  if (fit.mirrored) {
    return Status::error("fit_image_rotation: the mosaic is a mirror image of the tip's motion (rms residual " +
                         fixed(mirror.rms_um, 2) + " um mirrored vs " + fixed(rotation.rms_um, 2) +
                         " um rotated): check the image's row order (flipped y), not a rotation");
  }
  return Status::ok();
}

Status rotation_samples(const scan::TimedPath& path, const std::vector<StampedShift>& shifts, double interval_s,
                        double path_delay_s, std::vector<RotationSample>* out) {
  if (path.empty()) return Status::error("rotation_samples: the path is empty");
  if (!(interval_s > 0.0) || !std::isfinite(path_delay_s)) {
    return Status::error("rotation_samples: interval_s must be > 0 and path_delay_s finite");
  }
  for (std::size_t i = 1; i < shifts.size(); ++i) {
    if (shifts[i].stamp_ns < shifts[i - 1].stamp_ns) return Status::error("rotation_samples: shifts are not in stamp order");
  }
  const auto delay_ns = static_cast<std::int64_t>(std::llround(path_delay_s * 1e9));
  const auto interval_ns = static_cast<std::int64_t>(std::llround(interval_s * 1e9));
  std::vector<RotationSample> samples;
  std::int64_t anchor_ns = -1;  // the stamp of the sample's first valid frame
  RotationSample sum;
  for (const StampedShift& shift : shifts) {
    if (!shift.valid || shift.stamp_ns < path.start_ns() + delay_ns || shift.stamp_ns > path.end_ns() + delay_ns) continue;
    if (anchor_ns < 0) {  // the first valid frame: its dx is from before the path
      anchor_ns = shift.stamp_ns;
      continue;
    }
    sum.mosaic_dx_um += shift.dx_um;
    sum.mosaic_dy_um += shift.dy_um;
    if (shift.stamp_ns - anchor_ns < interval_ns) continue;
    const Eigen::Vector2d d = planned_displacement_um(path, anchor_ns - delay_ns, shift.stamp_ns - delay_ns);
    sum.tip_x_um = d.x();
    sum.tip_y_um = d.y();
    samples.push_back(sum);
    sum = RotationSample();
    anchor_ns = shift.stamp_ns;
  }
  *out = std::move(samples);
  return Status::ok();
}

Status write_probe_rotation_yaml(const std::string& path, const RotationFit& fit, const std::string& created) {
  if (fit.mirrored) return Status::error(path + ": the fit found a mirror image, not a rotation; not written");
  if (!std::isfinite(fit.image_rotation_deg) || std::abs(fit.image_rotation_deg) > 180.0) {
    return Status::error(path + ": image_rotation_deg must be finite and in [-180, 180]; not written");
  }
  return core::write_text_file(path, probe_rotation_text(fit, created.empty() ? marker::utc_timestamp() : created));
}

Status read_probe_rotation_yaml(const std::string& path, double* image_rotation_deg) {
  if (!std::filesystem::exists(path)) return Status::error(path + ": no such file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& error) {
    return Status::error(path + ": not valid YAML: " + error.what());
  }
  const std::string key = "mosaicker.ros__parameters.image_rotation_deg";
  const YAML::Node value = root.IsMap() && root["mosaicker"].IsMap() && root["mosaicker"]["ros__parameters"].IsMap()
                               ? root["mosaicker"]["ros__parameters"]["image_rotation_deg"]
                               : YAML::Node();
  if (!value.IsDefined() || !value.IsScalar()) return Status::error(path + ": " + key + ": missing");
  double deg = 0.0;
  try {
    deg = value.as<double>();
  } catch (const YAML::Exception&) {
    return Status::error(path + ": " + key + ": not a number (\"" + value.Scalar() + "\")");
  }
  if (!std::isfinite(deg) || std::abs(deg) > 180.0) return Status::error(path + ": " + key + ": must be in [-180, 180]");
  *image_rotation_deg = deg;
  return Status::ok();
}

}  // namespace endoscan::cli
