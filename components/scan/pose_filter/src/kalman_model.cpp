#include "kalman_model.hpp"

#include "endoscan/scan/euler_angles.hpp"

namespace endoscan::scan::model {
namespace {

constexpr double kNsToS = 1e-9;

/// Adds the white-acceleration noise of one (position, velocity) block triple over dt.
void add_cv_noise(StateMatrix& Q, int pos, int vel, double psd, double dt) {
  for (int a = 0; a < 3; ++a) {
    Q(pos + a, pos + a) += psd * dt * dt * dt / 3.0;
    Q(pos + a, vel + a) += psd * dt * dt / 2.0;
    Q(vel + a, pos + a) += psd * dt * dt / 2.0;
    Q(vel + a, vel + a) += psd * dt;
  }
}

/// The offset states uncorrelated with the rest, at their initial sd (zero without them).
void restart_offset_covariance(FilterState& state, const PoseFilterOptions& options) {
  state.P.middleRows<2>(kOffset).setZero();
  state.P.middleCols<2>(kOffset).setZero();
  if (!options.estimate_pcle_offset) return;
  const double sd = options.pcle_offset_initial_sd_m;
  state.P.block<2, 2>(kOffset, kOffset).diagonal().setConstant(sd * sd);
}

}  // namespace

void predict(FilterState& state, std::int64_t stamp_ns, const PoseFilterOptions& options) {
  if (!state.initialized || stamp_ns <= state.stamp_ns) return;
  const double dt = static_cast<double>(stamp_ns - state.stamp_ns) * kNsToS;
  StateMatrix F = StateMatrix::Identity();
  F.block<3, 3>(kPos, kVel).diagonal().setConstant(dt);
  F.block<3, 3>(kAng, kRate).diagonal().setConstant(dt);
  StateMatrix Q = StateMatrix::Zero();
  add_cv_noise(Q, kPos, kVel, options.accel_psd_translation, dt);
  add_cv_noise(Q, kAng, kRate, options.accel_psd_rotation, dt);
  if (options.estimate_pcle_offset && state.region >= 0) {
    Q.block<2, 2>(kOffset, kOffset).diagonal().setConstant(options.pcle_offset_psd * dt);
  }
  state.x = F * state.x;
  state.x.segment<3>(kAng) = wrap_angles(state.x.segment<3>(kAng));
  state.P = F * state.P * F.transpose() + Q;
  state.stamp_ns = stamp_ns;
}

Matrix6d camera_covariance(const CameraPoseMeasurement& m, const PoseFilterOptions& options) {
  if (m.has_covariance) return m.covariance;
  Matrix6d R = Matrix6d::Zero();
  R.diagonal().head<3>().setConstant(options.camera_position_sd_m * options.camera_position_sd_m);
  R.diagonal().tail<3>().setConstant(options.camera_orientation_sd_rad *
                                     options.camera_orientation_sd_rad);
  return R;
}

FilterState initial_state(const CameraPoseMeasurement& m, const PoseFilterOptions& options) {
  FilterState s;
  s.initialized = true;
  s.stamp_ns = m.stamp_ns;
  s.x.segment<3>(kPos) = m.position_m;
  s.x.segment<3>(kAng) = rpy_from_quaternion(m.orientation);
  const Matrix6d R = camera_covariance(m, options);
  s.P.block<3, 3>(kPos, kPos) = R.block<3, 3>(0, 0);
  s.P.block<3, 3>(kAng, kAng) = R.block<3, 3>(3, 3);
  s.P.block<3, 3>(kPos, kAng) = R.block<3, 3>(0, 3);
  s.P.block<3, 3>(kAng, kPos) = R.block<3, 3>(3, 0);
  const double v = options.initial_velocity_sd_mps;
  const double w = options.initial_rate_sd_radps;
  s.P.block<3, 3>(kVel, kVel).diagonal().setConstant(v * v);
  s.P.block<3, 3>(kRate, kRate).diagonal().setConstant(w * w);
  return s;
}

Innovation<6> camera_innovation(const FilterState& state, const CameraPoseMeasurement& m,
                                const PoseFilterOptions& options) {
  Innovation<6> in;
  const Eigen::Vector3d predicted_rpy = state.x.segment<3>(kAng);
  in.e.head<3>() = m.position_m - state.x.segment<3>(kPos);
  in.e.tail<3>() = wrap_angles(rpy_from_quaternion(m.orientation, predicted_rpy) - predicted_rpy);
  in.H.setZero();
  in.H.block<3, 3>(0, kPos).setIdentity();
  in.H.block<3, 3>(3, kAng).setIdentity();
  in.R = camera_covariance(m, options);
  return in;
}

Innovation<2> pcle_innovation(const FilterState& state, const Eigen::Vector2d& xy_m,
                              const Eigen::Isometry3d& T_camera_mosaic,
                              const PoseFilterOptions& options) {
  Innovation<2> in;
  const Eigen::Matrix<double, 3, 2> axes = T_camera_mosaic.linear().leftCols<2>();
  const Eigen::Vector3d from_origin = state.x.segment<3>(kPos) - T_camera_mosaic.translation();
  in.e = xy_m - axes.transpose() * from_origin - state.x.segment<2>(kOffset);
  in.H.setZero();
  in.H.block<2, 3>(0, kPos) = axes.transpose();
  in.H.block<2, 2>(0, kOffset).setIdentity();
  const double sd = options.pcle_position_sd_m;
  in.R = Eigen::Matrix2d::Identity() * sd * sd;
  return in;
}

void enter_region(FilterState& state, int region, const PoseFilterOptions& options) {
  if (state.region == region) return;
  state.region = region;
  state.x.segment<2>(kOffset).setZero();
  restart_offset_covariance(state, options);
}

void absorb_mosaic_jump(FilterState& state, const Innovation<2>& in, const PoseFilterOptions& options) {
  ++state.pcle_jumps;
  if (!options.estimate_pcle_offset) return;
  state.x.segment<2>(kOffset) += in.e;
  restart_offset_covariance(state, options);
}

void apply(FilterState& state, const Correction& c) {
  state.x += c.dx;
  state.x.segment<3>(kAng) = wrap_angles(state.x.segment<3>(kAng));
  state.P = 0.5 * (c.P + c.P.transpose());
}

}  // namespace endoscan::scan::model
