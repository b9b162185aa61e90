#pragma once
/// @file kalman_model.hpp
/// The linear model of the pose filter: state layout, prediction, the two measurement models
/// and the Kalman correction. Internal to endoscan_pose_filter.

#include "endoscan/scan/pose_filter_options.hpp"
#include "endoscan/scan/pose_measurements.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cstdint>

namespace endoscan::scan::model {

/// The paper's 12 states (position m, velocity m/s, roll-pitch-yaw rad, their rates rad/s)
/// followed by the 2 pCLE offset states (m), frozen at zero with zero covariance when
/// PoseFilterOptions::estimate_pcle_offset is off: then the filter is exactly the paper's.
constexpr int kStates = 14;
constexpr int kPos = 0;
constexpr int kVel = 3;
constexpr int kAng = 6;
constexpr int kRate = 9;
constexpr int kOffset = 12;

using StateVector = Eigen::Matrix<double, kStates, 1>;
using StateMatrix = Eigen::Matrix<double, kStates, kStates>;

struct FilterState {
  StateVector x = StateVector::Zero();
  StateMatrix P = StateMatrix::Zero();
  std::int64_t stamp_ns = 0;
  bool initialized = false;
  int region = -1;  ///< the region the offset states belong to, -1 for none yet
  std::uint64_t pcle_jumps = 0;  ///< pCLE positions past the gate (kept in the state: replays recount)
};

/// A linear measurement: innovation e = z - H x, its Jacobian H and noise R.
template <int M>
struct Innovation {
  Eigen::Matrix<double, M, 1> e;
  Eigen::Matrix<double, M, kStates> H;
  Eigen::Matrix<double, M, M> R;
};

/// A correction computed from a prior: dx = K e and the covariance after it, Joseph form.
struct Correction {
  StateVector dx;
  StateMatrix P;
};

/// Constant-velocity prediction to stamp_ns (no-op when not later than the state).
void predict(FilterState& state, std::int64_t stamp_ns, const PoseFilterOptions& options);

/// The state and covariance from the first camera measurement: zero velocity and rates.
FilterState initial_state(const CameraPoseMeasurement& m, const PoseFilterOptions& options);

/// The camera's measurement covariance: its own when given, else from the options.
Matrix6d camera_covariance(const CameraPoseMeasurement& m, const PoseFilterOptions& options);

/// C_c: position and orientation, the angle innovation wrapped to [-pi, pi].
Innovation<6> camera_innovation(const FilterState& state, const CameraPoseMeasurement& m,
                                const PoseFilterOptions& options);

/// C_p: the tip position along T_C^I's x and y axes (plus the offset states) against the
/// mosaic position xy_m, both in metres.
Innovation<2> pcle_innovation(const FilterState& state, const Eigen::Vector2d& xy_m,
                              const Eigen::Isometry3d& T_camera_mosaic,
                              const PoseFilterOptions& options);

/// Starts the offset states of a new region (zero, initial sd) when region differs.
void enter_region(FilterState& state, int region, const PoseFilterOptions& options);

/// True when the innovation lies beyond gate_sigma standard deviations of its prediction
/// (Mahalanobis distance; gate_sigma 0: never).
template <int M>
bool beyond_gate(const FilterState& state, const Innovation<M>& in, double gate_sigma) {
  if (gate_sigma <= 0.0) return false;
  const Eigen::Matrix<double, M, M> S = in.H * state.P * in.H.transpose() + in.R;
  return in.e.dot(S.llt().solve(in.e)) > gate_sigma * gate_sigma;
}

/// A pCLE position past the gate: the mosaic jumped, the probe did not. With offset states the
/// offset takes the whole innovation and its initial sd (its correlations dropped); the rest of
/// the state stays. Counted in state.pcle_jumps.
void absorb_mosaic_jump(FilterState& state, const Innovation<2>& in, const PoseFilterOptions& options);

/// Adds dx to the state, takes the corrected covariance and wraps the angles.
void apply(FilterState& state, const Correction& c);

/// Optimal-gain correction of the prior in state by one measurement.
template <int M>
Correction correction(const FilterState& state, const Innovation<M>& in) {
  const Eigen::Matrix<double, M, M> S = in.H * state.P * in.H.transpose() + in.R;
  const Eigen::Matrix<double, kStates, M> PHt = state.P * in.H.transpose();
  // K = P H^T S^-1, through the Cholesky factor of the symmetric positive S.
  const Eigen::Matrix<double, kStates, M> K = S.llt().solve(PHt.transpose()).transpose();
  const StateMatrix I_KH = StateMatrix::Identity() - K * in.H;
  // Joseph form: equal to (I - K H) P for this gain, but keeps P symmetric and positive.
  return {K * in.e, I_KH * state.P * I_KH.transpose() + K * in.R * K.transpose()};
}

}  // namespace endoscan::scan::model
