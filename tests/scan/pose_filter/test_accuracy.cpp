// Accuracy against known truth: fused against camera only, averaged against sequential fusion,
// the paper's 12 states against the offset states, out of contact and pCLE only.
#include "probe_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace endoscan::scan::test {
namespace {

struct Rms {
  double trans_mm = 0.0;
  double rot_deg = 0.0;
};

/// Delivers in arrival order and queries the estimate online at 80 Hz (between measurements,
/// as the component publishes), scored against the truth after a 2 s settling time.
Rms run(const PoseFilterOptions& options, bool with_pcle, double latency_s = 0.0,
        const SimConfig& config = {}) {
  ProbeSim sim(config);
  KalmanPoseFilter f;
  EXPECT_TRUE(f.configure(options)) << "options";
  EXPECT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  const std::vector<Delivery> all = sim.deliveries(with_pcle, latency_s);
  std::size_t next = 0;
  double sum_t = 0.0;
  double sum_r = 0.0;
  int n = 0;
  for (const double t : ticks(0.006, config.duration_s, 0.0125)) {
    for (; next < all.size() && all[next].arrival_ns <= ns(t); ++next) {
      EXPECT_TRUE(deliver(f, all[next]));
    }
    PoseEstimate e;
    if (t < 2.0 || !f.estimate_at(ns(t), &e)) continue;
    sum_t += (e.pose.translation() - sim.position(t)).squaredNorm();
    const double a = angle_between(Eigen::Quaterniond(e.pose.linear()), sim.orientation(t));
    sum_r += a * a;
    ++n;
  }
  EXPECT_GT(n, 1000);
  return {std::sqrt(sum_t / n) * 1e3, std::sqrt(sum_r / n) / kDeg};
}

PoseFilterOptions with(FusionMode fusion, bool offset) {
  PoseFilterOptions o;
  o.fusion = fusion;
  o.estimate_pcle_offset = offset;
  return o;
}

void print(const char* name, const Rms& r) {
  std::printf("  %-44s trans %.4f mm  rot %.4f deg\n", name, r.trans_mm, r.rot_deg);
}

/// Mean over three seeds.
Rms mean_run(const PoseFilterOptions& options, bool with_pcle) {
  Rms sum;
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    SimConfig c;
    c.seed = seed;
    const Rms r = run(options, with_pcle, 0.0, c);
    sum.trans_mm += r.trans_mm / 3.0;
    sum.rot_deg += r.rot_deg / 3.0;
  }
  return sum;
}

/// Each mode at its own best process noise: halving the gains (averaged) acts like a larger
/// R, so at one shared Q the comparison would only say which Q suits which form.
Rms best_tuned(FusionMode fusion) {
  const double psd_translation[] = {1e-9, 3e-9, 1e-8, 3e-8};
  const double psd_rotation[] = {1e-5, 3e-5, 1e-4, 3e-4};
  Rms best{1e9, 1e9};
  for (int i = 0; i < 4; ++i) {  // translation and rotation are independent in the model
    PoseFilterOptions o = with(fusion, true);
    o.accel_psd_translation = psd_translation[i];
    o.accel_psd_rotation = psd_rotation[i];
    const Rms r = mean_run(o, true);
    best.trans_mm = std::min(best.trans_mm, r.trans_mm);
    best.rot_deg = std::min(best.rot_deg, r.rot_deg);
  }
  return best;
}

TEST(PoseFilterAccuracy, FusionBeatsCameraOnlyAndTheDefaultIsTheBetterMode) {
  const Rms camera = mean_run({}, false);
  const Rms seq = mean_run(with(FusionMode::kSequential, true), true);
  const Rms avg = mean_run(with(FusionMode::kAveraged, true), true);
  const Rms seq_paper = mean_run(with(FusionMode::kSequential, false), true);
  const Rms avg_paper = mean_run(with(FusionMode::kAveraged, false), true);
  const Rms seq_best = best_tuned(FusionMode::kSequential);
  const Rms avg_best = best_tuned(FusionMode::kAveraged);
  std::printf("RMS error, 18 s of raster at 0.8 mm/s, queried at 80 Hz, 3 seeds:\n");
  print("camera only (default Q)", camera);
  print("sequential + offset states (default)", seq);
  print("averaged + offset states", avg);
  print("sequential, paper's 12 states", seq_paper);
  print("averaged, paper's 12 states (the paper)", avg_paper);
  print("sequential + offset, each at its best Q", seq_best);
  print("averaged + offset, each at its best Q", avg_best);
  EXPECT_LT(seq.trans_mm, 0.7 * camera.trans_mm);
  EXPECT_LT(seq.rot_deg, 1.05 * camera.rot_deg);
  EXPECT_LT(seq.trans_mm, seq_paper.trans_mm);  // the offset states pay off
  EXPECT_EQ(PoseFilterOptions{}.fusion, FusionMode::kSequential);
  EXPECT_TRUE(PoseFilterOptions{}.estimate_pcle_offset);
  EXPECT_LT(seq_best.trans_mm, avg_best.trans_mm);  // the default is the better form
  EXPECT_LT(seq_best.rot_deg, avg_best.rot_deg);
}

TEST(PoseFilterAccuracy, LatencyOfTheCameraCostsLittle) {
  const Rms on_time = run({}, true, 0.0);
  const Rms late = run({}, true, 0.04);
  print("camera on time", on_time);
  print("camera 40 ms late", late);
  EXPECT_LT(late.trans_mm, 1.5 * on_time.trans_mm + 0.005);
}

TEST(PoseFilterAccuracy, CameraOnlyOutOfContactStillTracks) {
  ProbeSim sim;
  KalmanPoseFilter f;
  ASSERT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  for (const Delivery& d0 : sim.deliveries(true, 0.0)) {
    Delivery d = d0;
    d.pcle.valid = false;  // out of contact: the mosaicker flags every shift invalid
    ASSERT_TRUE(deliver(f, d));
  }
  EXPECT_GT(f.counters().pcle_flagged_invalid, 1000U);
  EXPECT_EQ(f.counters().pcle_accepted, 0U);
  const Rms camera = run({}, false);
  EXPECT_LT(camera.trans_mm, 0.05);  // raw camera noise: 0.087 mm (norm of 3 x 0.05)
  EXPECT_LT(camera.rot_deg, 0.4);
  PoseEstimate e;
  const double t = sim.config().duration_s - 0.01;
  ASSERT_TRUE(f.estimate_at(ns(t), &e));
  EXPECT_LT((e.pose.translation() - sim.position(t)).norm(), 2e-4);
}

/// Worst position error over the 0.5 s after a mosaic jump of 0.4 mm at 8 s (every later pCLE
/// position shifted by it, as after a false match), and the jumps the filter counted.
std::pair<double, std::uint64_t> error_after_mosaic_jump(const PoseFilterOptions& options) {
  ProbeSim sim;
  KalmanPoseFilter f;
  EXPECT_TRUE(f.configure(options));
  EXPECT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  double worst_m = 0.0;
  for (Delivery d : sim.deliveries(true, 0.0)) {
    const double t = static_cast<double>(d.arrival_ns) * 1e-9;
    if (!d.camera && t > 8.0) d.pcle.x_um += 400.0;
    EXPECT_TRUE(deliver(f, d));
    PoseEstimate e;
    if (t < 7.5 || t > 8.5 || !f.estimate_at(d.arrival_ns, &e)) continue;
    worst_m = std::max(worst_m, (e.pose.translation() - sim.position(t)).norm());
  }
  return {worst_m, f.pcle_jumps()};
}

// The probe cannot move 0.4 mm in one frame; the mosaic can (a false match, a frame placed at
// the camera's estimate). The gate gives the jump to the offset states; without it the
// position follows the mosaic and the visual servo drags the probe after it.
TEST(PoseFilterAccuracy, AMosaicJumpMovesTheOffsetNotThePosition) {
  const auto [gated_m, jumps] = error_after_mosaic_jump({});
  PoseFilterOptions no_gate;
  no_gate.pcle_gate_sigma = 0.0;
  const auto [ungated_m, no_jumps] = error_after_mosaic_jump(no_gate);
  std::printf("  worst error around a 0.4 mm mosaic jump: gated %.3f mm (%llu jumps), ungated %.3f mm\n",
              gated_m * 1e3, static_cast<unsigned long long>(jumps), ungated_m * 1e3);
  EXPECT_LT(gated_m, 5e-5);
  EXPECT_GE(jumps, 1U);
  EXPECT_LE(jumps, 2U);  // the jump once (maybe its first frames twice), not every frame after it
  EXPECT_GT(ungated_m, 2e-4);
  EXPECT_EQ(no_jumps, 0U);
}

TEST(PoseFilterAccuracy, PcleOnlyForAWhileKeepsTheOutOfPlaneCovarianceFinite) {
  ProbeSim sim;
  KalmanPoseFilter f;
  ASSERT_TRUE(f.set_region("r1", sim.filter_T_mosaic()));
  const Eigen::Vector3d n = sim.normal();
  const Eigen::Matrix<double, 3, 2> in_plane = sim.filter_T_mosaic().linear().leftCols<2>();
  double out_of_plane_at_loss = 0.0;
  for (const Delivery& d : sim.deliveries(true, 0.0)) {
    const double t = static_cast<double>(d.arrival_ns) * 1e-9;
    if (d.camera && t > 8.0) continue;  // the marker is lost after 8 s
    ASSERT_TRUE(deliver(f, d));
    PoseEstimate e;
    if (!f.initialized()) continue;  // the pCLE frame before the first camera pose
    ASSERT_TRUE(f.estimate_at(d.arrival_ns, &e));
    const Eigen::Matrix3d P = e.covariance.topLeftCorner<3, 3>();
    ASSERT_TRUE(P.allFinite());
    if (t <= 8.0) out_of_plane_at_loss = n.dot(P * n);
    const Eigen::Matrix2d P_in = in_plane.transpose() * P * in_plane;
    // Relative in-plane motion stays known from the mosaic; only its offset's walk adds.
    EXPECT_LT(std::sqrt(P_in.trace() / 2), 6e-5) << "t " << t;
  }
  PoseEstimate e;
  ASSERT_TRUE(f.estimate_at(ns(19.99), &e));
  const double out_of_plane = n.dot(e.covariance.topLeftCorner<3, 3>() * n);
  std::printf("  out-of-plane sd: %.4f mm with the camera, %.4f mm after 12 s of pCLE only\n",
              std::sqrt(out_of_plane_at_loss) * 1e3, std::sqrt(out_of_plane) * 1e3);
  EXPECT_GT(out_of_plane, 4.0 * out_of_plane_at_loss);  // it grows...
  EXPECT_LT(std::sqrt(out_of_plane), 0.05);             // ...and stays finite (< 5 cm)
  const Eigen::Vector3d err = e.pose.translation() - sim.position(19.99);
  EXPECT_LT((in_plane.transpose() * err).norm(), 1e-4);  // in-plane still tracked
}

}  // namespace
}  // namespace endoscan::scan::test
