#include "endoscan/sim/psm_error_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace endoscan::sim {
namespace {

void require(bool ok, const char* field, const char* why) {
  if (!ok) throw std::invalid_argument(std::string("PsmErrorModelConfig.") + field + ": " + why);
}

bool non_negative(const PsmJoints& v) { return v.allFinite() && (v.array() >= 0.0).all(); }

void validate(const PsmErrorModelConfig& c) {
  require(non_negative(c.joint_zero_error_max), "joint_zero_error_max", "must be finite and >= 0");
  require(c.insertion_scale_error_max >= 0.0 && c.insertion_scale_error_max < 0.1,
          "insertion_scale_error_max", "must be in [0, 0.1)");
  require(c.rcm_offset_m >= 0.0 && c.rcm_offset_m < 0.01, "rcm_offset_m", "must be in [0, 0.01) m");
  require(c.tool_rotation_error_rad >= 0.0 && c.tool_rotation_error_rad < 0.5, "tool_rotation_error_rad",
          "must be in [0, 0.5) rad");
  require(c.wrist_offset_error_max_m >= 0.0 && c.wrist_offset_error_max_m < 0.005,
          "wrist_offset_error_max_m", "must be in [0, 0.005) m");
  require(c.ee_length_error_max_m >= 0.0 && c.ee_length_error_max_m < 0.005, "ee_length_error_max_m",
          "must be in [0, 0.005) m");
  require(c.calibration_min_fraction >= 0.0 && c.calibration_min_fraction <= 1.0,
          "calibration_min_fraction", "must be in [0, 1]");
  require(c.gravity_direction_base.allFinite() && std::abs(c.gravity_direction_base.norm() - 1.0) < 1e-6,
          "gravity_direction_base", "must be a unit vector");
  require(c.shaft_sag_rad_per_m >= 0.0 && c.shaft_sag_rad_per_m < 10.0, "shaft_sag_rad_per_m", "must be in [0, 10)");
  require(std::isfinite(c.insertion_stretch_m) && std::abs(c.insertion_stretch_m) < 0.01,
          "insertion_stretch_m", "must be in (-0.01, 0.01) m");
  require(c.wrist_stretch_fraction >= 0.0 && c.wrist_stretch_fraction < 0.5, "wrist_stretch_fraction",
          "must be in [0, 0.5)");
  require(non_negative(c.backlash_rad) && c.backlash_rad.maxCoeff() < 0.2, "backlash_rad",
          "must be in [0, 0.2) per joint");
  require(c.servo_time_constant_s > 0.0 && c.servo_time_constant_s < 1.0, "servo_time_constant_s",
          "must be in (0, 1) s");
  require(c.rate_limit.allFinite() && (c.rate_limit.array() > 0.0).all(), "rate_limit", "must be > 0 per joint");
  require(non_negative(c.measurement_noise_std), "measurement_noise_std", "must be finite and >= 0");
}

}  // namespace

PsmErrorModelConfig PsmErrorModelConfig::ideal() {
  PsmErrorModelConfig c;
  c.joint_zero_error_max.setZero();
  c.insertion_scale_error_max = 0.0;
  c.rcm_offset_m = 0.0;
  c.tool_rotation_error_rad = 0.0;
  c.wrist_offset_error_max_m = 0.0;
  c.ee_length_error_max_m = 0.0;
  c.shaft_sag_rad_per_m = 0.0;
  c.insertion_stretch_m = 0.0;
  c.wrist_stretch_fraction = 0.0;
  c.backlash_rad.setZero();
  c.measurement_noise_std.setZero();
  return c;
}

PsmErrorModel::PsmErrorModel(const PsmErrorModelConfig& config, const PsmKinematicsConfig& nominal)
    : config_((validate(config), config)), rng_(config.seed), true_kinematics_(draw_true_kinematics(nominal)) {
  tool_rotation_error_ = Eigen::AngleAxisd(config_.tool_rotation_error_rad, draw_direction()).toRotationMatrix();
  reset(PsmJoints::Zero());
}

double PsmErrorModel::draw_signed(double max) {
  std::uniform_real_distribution<double> magnitude(config_.calibration_min_fraction, 1.0);
  std::bernoulli_distribution negative(0.5);
  const double value = max * magnitude(rng_);
  return negative(rng_) ? -value : value;
}

Vec3 PsmErrorModel::draw_direction() {
  std::normal_distribution<double> unit(0.0, 1.0);
  for (;;) {
    const Vec3 v(unit(rng_), unit(rng_), unit(rng_));
    if (v.norm() > 1e-6) return v.normalized();  // isotropic: a normalised Gaussian vector
  }
}

PsmKinematicsConfig PsmErrorModel::draw_true_kinematics(const PsmKinematicsConfig& nominal) {
  PsmKinematicsConfig truth = nominal;
  for (int i = 0; i < 6; ++i) truth.joint_zero_offset[i] += draw_signed(config_.joint_zero_error_max[i]);
  truth.insertion_scale *= 1.0 + draw_signed(config_.insertion_scale_error_max);
  truth.rcm_position_m += config_.rcm_offset_m * draw_direction();
  truth.wrist_offset_m += draw_signed(config_.wrist_offset_error_max_m);
  truth.ee_length_m += draw_signed(config_.ee_length_error_max_m);
  // The true arm may reach slightly past the nominal limits: limits bind the motors, not truth.
  truth.lower_limit.array() -= 1.0;
  truth.upper_limit.array() += 1.0;
  return truth;
}

Pose PsmErrorModel::true_pose() const {
  Pose pose = true_kinematics_.forward(actual_);
  pose.linear() = pose.linear() * tool_rotation_error_;
  return pose;
}

void PsmErrorModel::reset(const PsmJoints& q) {
  motor_ = q;
  velocity_.setZero();
  backlash_out_ = q;
  update_outputs();
}

void PsmErrorModel::step(const PsmJoints& q_setpoint, double dt_s) {
  if (!(dt_s > 0.0 && dt_s <= 0.1)) throw std::invalid_argument("PsmErrorModel::step: dt_s must be in (0, 0.1] s");
  if (!q_setpoint.allFinite()) throw std::invalid_argument("PsmErrorModel::step: q_setpoint is not finite");
  // Exact first-order response over the step; the rate limit then caps what the motor can do.
  const double alpha = 1.0 - std::exp(-dt_s / config_.servo_time_constant_s);
  const PsmJoints max_delta = config_.rate_limit * dt_s;
  const PsmJoints delta = ((q_setpoint - motor_) * alpha).cwiseMax(-max_delta).cwiseMin(max_delta);
  motor_ += delta;
  velocity_ = delta / dt_s;
  // Play operator: the driven joint only moves once the motor has taken up the slack.
  const PsmJoints half_band = 0.5 * config_.backlash_rad;
  backlash_out_ = backlash_out_.cwiseMax(motor_ - half_band).cwiseMin(motor_ + half_band);
  update_outputs();
}

void PsmErrorModel::hold() {
  velocity_.setZero();
  update_outputs();
}

void PsmErrorModel::update_outputs() {
  actual_ = backlash_out_ + deflection(motor_);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 6; ++i) measured_[i] = motor_[i] + config_.measurement_noise_std[i] * unit(rng_);
}

PsmJoints PsmErrorModel::deflection(const PsmJoints& q) const {
  PsmJoints d = PsmJoints::Zero();
  const Vec3& g = config_.gravity_direction_base;
  const Vec3 shaft = psm_shaft_direction(q[0], q[1]);
  const double depth = q[2] - true_kinematics_.config().insertion_offset_m;
  // The shaft's tip droops along the part of gravity normal to it; yaw and pitch move the
  // shaft along orthogonal directions, so the droop splits into the two by projection.
  const Vec3 droop = config_.shaft_sag_rad_per_m * depth * (g - g.dot(shaft) * shaft);
  const double c_pitch = std::cos(q[1]);
  const Vec3 d_shaft_d_yaw(-c_pitch * std::cos(q[0]), 0.0, c_pitch * std::sin(q[0]));
  const Vec3 d_shaft_d_pitch(std::sin(q[1]) * std::sin(q[0]), c_pitch, std::sin(q[1]) * std::cos(q[0]));
  d[0] = droop.dot(d_shaft_d_yaw) / std::max(c_pitch * c_pitch, 1e-6);
  d[1] = droop.dot(d_shaft_d_pitch);
  d[2] = config_.insertion_stretch_m * g.dot(shaft);
  d[4] = -config_.wrist_stretch_fraction * q[4];
  d[5] = -config_.wrist_stretch_fraction * q[5];
  return d;
}

}  // namespace endoscan::sim
