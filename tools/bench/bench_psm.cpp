// Benchmarks of the simulated PSM's hot paths: PsmSim::step (the 100 Hz publishing loop runs
// one call per period), servo_cp (validation + IK per command) and the closed-form IK, the
// latter side by side with the obvious alternative, a Newton (Gauss-Newton) IK.
#include "endoscan/sim/psm_kinematics.hpp"
#include "endoscan/sim/psm_sim.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

namespace endoscan::sim {
namespace {

PsmSim ready_sim(const PsmSimConfig& config) {
  PsmSim sim(config);
  sim.state_command("enable");
  sim.state_command("home");
  for (int i = 0; i < 500 && !(sim.crtk().ready() && !sim.is_busy()); ++i) sim.step(0.01);
  return sim;
}

std::vector<Pose> workspace_poses(std::size_t count) {
  const PsmKinematics kinematics;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> outer(-0.4, 0.4);
  std::uniform_real_distribution<double> insertion(0.05, 0.15);
  std::uniform_real_distribution<double> wrist(-0.8, 0.8);
  std::vector<Pose> poses;
  for (std::size_t i = 0; i < count; ++i) {
    PsmJoints q;
    q << outer(rng), outer(rng), insertion(rng), 2.0 * outer(rng), wrist(rng), wrist(rng);
    poses.push_back(kinematics.forward(q));
  }
  return poses;
}

// 6-vector pose error: translation (m) and rotation vector (rad) of `current` to `goal`.
Eigen::Matrix<double, 6, 1> pose_error(const Pose& current, const Pose& goal) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = goal.translation() - current.translation();
  const Eigen::AngleAxisd d(goal.linear() * current.linear().transpose());
  e.tail<3>() = d.angle() * d.axis();
  return e;
}

// The alternative: Gauss-Newton on a finite-difference Jacobian, from a fixed seed posture.
PsmJoints newton_ik(const PsmKinematics& kinematics, const Pose& goal, PsmJoints q) {
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Pose current = kinematics.forward(q);
    const Eigen::Matrix<double, 6, 1> e = pose_error(current, goal);
    if (e.norm() < 1e-12) break;
    Eigen::Matrix<double, 6, 6> J;
    for (int j = 0; j < 6; ++j) {
      PsmJoints dq = q;
      dq[j] += 1e-7;
      J.col(j) = pose_error(current, kinematics.forward(dq)) / 1e-7;
    }
    q += J.colPivHouseholderQr().solve(e);
  }
  return q;
}

void BM_PsmSimStep(benchmark::State& state) {
  PsmSimConfig config;
  config.substep_s = static_cast<double>(state.range(1)) * 1e-6;
  PsmSim sim = ready_sim(config);
  const double dt_s = static_cast<double>(state.range(0)) * 1e-6;
  for ([[maybe_unused]] auto _ : state) {
    sim.step(dt_s);
    benchmark::DoNotOptimize(sim.measured_cp());
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(dt_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
// step(1 ms) and step(10 ms), each with the default 1 ms substep and, for comparison, one 10 ms substep.
BENCHMARK(BM_PsmSimStep)->Args({1000, 1000})->Args({10000, 1000})->Args({10000, 10000});

void BM_PsmSimServoCp(benchmark::State& state) {
  PsmSim sim = ready_sim(PsmSimConfig{});
  const Pose a = sim.setpoint_cp();
  Pose b = a;
  b.translation() += Vec3(0.0001, 0.0, 0.0);
  bool flip = false;
  for ([[maybe_unused]] auto _ : state) {
    benchmark::DoNotOptimize(sim.servo_cp(flip ? a : b));
    flip = !flip;
  }
}
BENCHMARK(BM_PsmSimServoCp);

void BM_PsmForward(benchmark::State& state) {
  const PsmKinematics kinematics;
  PsmJoints q;
  q << 0.1, -0.2, 0.07, 0.3, 0.2, -0.1;
  for ([[maybe_unused]] auto _ : state) benchmark::DoNotOptimize(kinematics.forward(q));
}
BENCHMARK(BM_PsmForward);

void BM_PsmInverseClosedForm(benchmark::State& state) {
  const PsmKinematics kinematics;
  const std::vector<Pose> poses = workspace_poses(256);
  std::size_t i = 0;
  for ([[maybe_unused]] auto _ : state) benchmark::DoNotOptimize(kinematics.inverse(poses[i++ % poses.size()]));
}
BENCHMARK(BM_PsmInverseClosedForm);

void BM_PsmInverseNewton(benchmark::State& state) {
  const PsmKinematics kinematics;
  const std::vector<Pose> poses = workspace_poses(256);
  const PsmJoints seed = (PsmJoints() << 0.0, 0.0, 0.1, 0.0, 0.0, 0.0).finished();
  std::size_t i = 0;
  for ([[maybe_unused]] auto _ : state) benchmark::DoNotOptimize(newton_ik(kinematics, poses[i++ % poses.size()], seed));
  // Not timed: that the alternative really converges (worst pose error over the set, m + rad).
  double worst = 0.0;
  for (const Pose& goal : poses) {
    worst = std::max(worst, pose_error(kinematics.forward(newton_ik(kinematics, goal, seed)), goal).norm());
  }
  state.counters["worst_residual"] = worst;
}
BENCHMARK(BM_PsmInverseNewton);

}  // namespace
}  // namespace endoscan::sim

BENCHMARK_MAIN();
