// The pose_filter component in-process on a real Node and executor, fed over DDS by a second
// node with a known probe motion (the pose filter tests' raster on a tilted plane): noisy
// camera poses with covariance at 25 Hz, exact mosaic shifts at 80 Hz and the region's T_C^I.
// /probe/pose comes at >= 80 Hz, beats the camera's noise (more so with the shifts), carries a
// positive definite covariance that shrinks with the shifts, uses late camera poses, stops
// when the camera goes stale and resumes; bad parameters are refused naming the key.
#include "../pose_filter/probe_sim.hpp"
#include "child_process.hpp"
#include "pose_filter_component.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/geometry/pose_msgs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace {

using endoscan::test::wait_until;
using Q = endoscan::core::QosProfile;
using PoseMsg = geometry_msgs::msg::PoseWithCovarianceStamped;
using endoscan::scan::test::ProbeSim;
using endoscan::scan::test::SimConfig;
using endoscan_msgs::msg::MosaicInfo;
using endoscan_msgs::msg::MosaicShift;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

constexpr double kWaitS = 20.0;
constexpr double kCameraPeriodS = 0.04;   // 25 Hz
constexpr double kPclePeriodS = 0.0125;   // 80 Hz
constexpr double kStaleAfterS = 0.25;     // the default
constexpr double kDeg = endoscan::scan::test::kDeg;

/// One /probe/pose as received.
struct Received {
  std::int64_t stamp_ns = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Matrix6d covariance = Matrix6d::Zero();
};

struct Inbox {
  std::mutex mutex;
  std::vector<Received> poses;
  std::vector<std::string> frames;

  std::vector<Received> between(std::int64_t from_ns, std::int64_t to_ns) {
    std::lock_guard<std::mutex> lock(mutex);
    std::vector<Received> out;
    for (const Received& r : poses) {
      if (r.stamp_ns >= from_ns && r.stamp_ns < to_ns) out.push_back(r);
    }
    return out;
  }
};

/// Errors of a set of received poses against the truth, and their mean position variance.
struct Score {
  std::size_t n = 0;
  double trans_um = 0.0;    ///< RMS of |p - p_true|
  double rot_deg = 0.0;     ///< RMS angle
  double pos_var_um2 = 0.0; ///< mean trace of the position block
  bool all_positive_definite = true;
};

/// Which inputs a stretch of the feed sends.
struct Feed {
  double from_s = 0.0;
  double to_s = 0.0;
  bool camera = true;
  bool shifts = true;
  int late_every = 0;  ///< > 0: every n-th camera pose is sent kLateS after its stamp
};
constexpr double kLateS = 0.1;
/// Camera poses are best effort (sensor data QoS): a loaded machine may lose one or two.
constexpr std::uint64_t kMayLose = 2;

class PoseFilterComponentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SimConfig config;
    config.drift_mps.setZero();          // exact shifts: no drift,
    config.origin_error_m.setZero();     // the true T_C^I,
    config.pcle_sd_m = 0.0;              // no noise
    sim_ = std::make_unique<ProbeSim>(config);
    endoscan::core::ContextOptions options;
    options.domain_id = endoscan::test::random_domain_id();
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "pose_filter_test", endoscan::core::Params());
    camera_pub_ = node_->create_publisher<PoseMsg>("/probe/camera_pose_with_covariance", Q::sensor_data());
    shift_pub_ = node_->create_publisher<MosaicShift>("/mosaic/shift", Q::default_profile().with_depth(50));
    info_pub_ = node_->create_publisher<MosaicInfo>("/mosaic/info", Q::default_profile());
    Inbox& in = inbox_;
    pose_sub_ = node_->create_subscription<PoseMsg>("/probe/pose", Q::default_profile().with_depth(100),
                                                    [&in](const PoseMsg& m) {
                                                      Received r;
                                                      r.stamp_ns = endoscan::core::from_time_msg(m.header().stamp());
                                                      (void)endoscan::geometry::from_pose_msg(m.pose().pose(), &r.pose);
                                                      for (std::size_t k = 0; k < 36; ++k) {
                                                        r.covariance(static_cast<Eigen::Index>(k / 6),
                                                                     static_cast<Eigen::Index>(k % 6)) =
                                                            m.pose().covariance().at(k);
                                                      }
                                                      std::lock_guard<std::mutex> lock(in.mutex);
                                                      in.poses.push_back(r);
                                                      in.frames.push_back(m.header().frame_id());
                                                    });
    node_->start();
  }
  void TearDown() override {
    stop_filter();
    if (node_) node_->stop();
  }

  endoscan::core::Params params(const std::vector<std::pair<std::string, std::string>>& values) {
    endoscan::core::Params p("pose_filter", {});
    p.set("stats_period_s", "1.0", "test");
    for (const auto& [key, value] : values) p.set(key, value, "test");
    return p;
  }

  // The component as the host builds it: its own node on the shared context.
  void start_filter(const std::vector<std::pair<std::string, std::string>>& values = {}) {
    filter_node_ = std::make_unique<endoscan::core::Node>(*context_, "pose_filter", params(values));
    component_ = std::make_unique<endoscan::scan::PoseFilterComponent>(*filter_node_, filter_node_->params());
    filter_node_->params().check_all_declared();
    filter_node_->start();
    ASSERT_TRUE(wait_until([&] {
      return camera_pub_->matched_count() > 0 && shift_pub_->matched_count() > 0 && info_pub_->matched_count() > 0 &&
             pose_sub_->matched_count() > 0;
    }, kWaitS));
    t0_ns_ = filter_node_->now_ns() + 200'000'000;  // the motion's t = 0, a little ahead
  }
  void stop_filter() {
    if (filter_node_) filter_node_->stop();
  }

  std::int64_t stamp(double t_s) const { return t0_ns_ + endoscan::scan::test::ns(t_s); }
  double t_of(std::int64_t stamp_ns) const { return 1e-9 * static_cast<double>(stamp_ns - t0_ns_); }

  void send_info() {
    MosaicInfo info;
    info.header().stamp(endoscan::core::to_time_msg(filter_node_->now_ns()));
    info.header().frame_id("mosaic_r1");
    info.region_id("r1");
    info.origin_pose_known(true);
    info.origin_pose(endoscan::geometry::to_pose_msg(sim_->filter_T_mosaic()));
    info_pub_->publish(info);
  }

  PoseMsg camera_msg(double t) {
    const endoscan::scan::CameraPoseMeasurement m = sim_->camera_at(t);
    const double sd_m = sim_->config().camera_position_sd_m;
    const double sd_rad = sim_->config().camera_rotation_sd_rad;
    Matrix6d covariance = Matrix6d::Zero();
    covariance.diagonal() << sd_m * sd_m, sd_m * sd_m, sd_m * sd_m, sd_rad * sd_rad, sd_rad * sd_rad, sd_rad * sd_rad;
    Eigen::Isometry3d pose = Eigen::Translation3d(m.position_m) * m.orientation;
    camera_error2_m2_ += (m.position_m - sim_->position(t)).squaredNorm();
    ++camera_sent_;
    return endoscan::geometry::to_pose_with_covariance_stamped(pose, covariance, stamp(t), "camera");
  }

  MosaicShift shift_msg(double t) {
    const endoscan::scan::PcleShiftMeasurement m = sim_->pcle_at(t);
    MosaicShift s;
    s.header().stamp(endoscan::core::to_time_msg(stamp(t)));
    s.header().frame_id("mosaic_r1");
    s.region_id(m.region_id);
    s.x_um(m.x_um);
    s.y_um(m.y_um);
    s.ncc(0.9);
    s.valid(true);
    return s;
  }

  /// Sends the feed in real time: each message at its stamp (late ones kLateS after it).
  void feed(const Feed& f) {
    struct Event {
      double send_s;
      double t_s;
      bool camera;
    };
    std::vector<Event> events;
    int camera_index = 0;
    for (const double t : endoscan::scan::test::ticks(0.003, f.to_s, kCameraPeriodS)) {
      if (!f.camera || t < f.from_s) continue;
      const bool late = f.late_every > 0 && ++camera_index % f.late_every == 0;
      events.push_back({late ? t + kLateS : t, t, true});
      if (late) ++late_sent_;
    }
    for (const double t : endoscan::scan::test::ticks(0.0, f.to_s, kPclePeriodS)) {
      if (f.shifts && t >= f.from_s) events.push_back({t, t, false});
    }
    std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.send_s < b.send_s; });
    for (const Event& e : events) {
      std::this_thread::sleep_until(std::chrono::system_clock::time_point(
          std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(stamp(e.send_s)))));
      if (e.camera) {
        camera_pub_->publish(camera_msg(e.t_s));
      } else {
        shift_pub_->publish(shift_msg(e.t_s));
      }
    }
  }

  Score score(double from_s, double to_s) {
    Score s;
    double sum_t = 0.0;
    double sum_r = 0.0;
    double sum_var = 0.0;
    for (const Received& r : inbox_.between(stamp(from_s), stamp(to_s))) {
      const double t = t_of(r.stamp_ns);
      sum_t += (r.pose.translation() - sim_->position(t)).squaredNorm();
      const double a = Eigen::Quaterniond(r.pose.linear()).angularDistance(sim_->orientation(t));
      sum_r += a * a;
      sum_var += r.covariance.topLeftCorner<3, 3>().trace();
      const bool symmetric = (r.covariance - r.covariance.transpose()).cwiseAbs().maxCoeff() <=
                             1e-9 * r.covariance.cwiseAbs().maxCoeff();
      if (!symmetric || r.covariance.llt().info() != Eigen::Success) s.all_positive_definite = false;
      ++s.n;
    }
    if (s.n == 0) return s;
    const auto n = static_cast<double>(s.n);
    s.trans_um = 1e6 * std::sqrt(sum_t / n);
    s.rot_deg = std::sqrt(sum_r / n) / kDeg;
    s.pos_var_um2 = 1e12 * sum_var / n;
    return s;
  }

  double camera_rms_um() const { return 1e6 * std::sqrt(camera_error2_m2_ / std::max(1, camera_sent_)); }

  std::unique_ptr<ProbeSim> sim_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_, filter_node_;
  std::unique_ptr<endoscan::scan::PoseFilterComponent> component_;
  std::int64_t t0_ns_ = 0;
  double camera_error2_m2_ = 0.0;
  int camera_sent_ = 0;
  int late_sent_ = 0;
  Inbox inbox_;
  std::shared_ptr<endoscan::core::Publisher<PoseMsg>> camera_pub_;
  std::shared_ptr<endoscan::core::Publisher<MosaicShift>> shift_pub_;
  std::shared_ptr<endoscan::core::Publisher<MosaicInfo>> info_pub_;
  std::shared_ptr<endoscan::core::Subscription<PoseMsg>> pose_sub_;
};

void print(const char* name, const Score& s) {
  std::printf("[pose_filter] %-26s %4zu poses: trans RMS %.1f um, rot RMS %.3f deg, position sd %.1f um\n", name, s.n,
              s.trans_um, s.rot_deg, std::sqrt(s.pos_var_um2));
}

TEST_F(PoseFilterComponentTest, PublishesAt80HzOrMoreBeatingTheCameraAndBetterWithShifts) {
  start_filter();
  feed({0.0, 4.0, true, false, 0});  // camera only: no T_C^I yet
  send_info();
  feed({4.0, 8.0, true, true, 0});
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  stop_filter();

  const Score camera_only = score(1.5, 4.0);
  const Score fused = score(5.5, 8.0);
  const std::size_t n = inbox_.between(stamp(1.0), stamp(8.0)).size();
  const double rate_hz = static_cast<double>(n) / 7.0;
  std::printf("[pose_filter] /probe/pose at %.1f Hz; raw camera position error RMS %.1f um\n", rate_hz,
              camera_rms_um());
  print("camera only", camera_only);
  print("camera + shifts", fused);
  EXPECT_GE(rate_hz, 80.0);
  {
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    ASSERT_FALSE(inbox_.frames.empty());
    EXPECT_TRUE(std::all_of(inbox_.frames.begin(), inbox_.frames.end(), [](const std::string& f) { return f == "camera"; }));
  }
  ASSERT_GT(camera_only.n, 200U);
  ASSERT_GT(fused.n, 200U);
  EXPECT_LT(camera_only.trans_um, 0.8 * camera_rms_um());
  EXPECT_LT(fused.trans_um, 0.8 * camera_only.trans_um);
  EXPECT_LT(camera_only.rot_deg, std::sqrt(3.0) * sim_->config().camera_rotation_sd_rad / kDeg);
  EXPECT_TRUE(camera_only.all_positive_definite);
  EXPECT_TRUE(fused.all_positive_definite);
  EXPECT_LT(fused.pos_var_um2, 0.6 * camera_only.pos_var_um2);  // two of three axes measured in-plane
  const endoscan::scan::PoseFilterCounters c = component_->counters();
  EXPECT_GE(c.camera_accepted + kMayLose, static_cast<std::uint64_t>(camera_sent_));
  EXPECT_EQ(c.rejected_too_old + c.rejected_invalid + c.rejected_unknown_region, 0U);
}

TEST_F(PoseFilterComponentTest, LateCameraPosesAreReplayedInStampOrderNotDropped) {
  start_filter();
  send_info();
  feed({0.0, 5.0, true, true, 3});  // every third camera pose 100 ms late, behind newer shifts
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  stop_filter();
  const endoscan::scan::PoseFilterCounters c = component_->counters();
  std::printf("[pose_filter] %d camera poses (%d late): %llu accepted, %llu late replayed, %llu too old\n",
              camera_sent_, late_sent_, static_cast<unsigned long long>(c.camera_accepted),
              static_cast<unsigned long long>(c.late_replayed), static_cast<unsigned long long>(c.rejected_too_old));
  ASSERT_GT(late_sent_, 30);
  EXPECT_GE(c.camera_accepted + kMayLose, static_cast<std::uint64_t>(camera_sent_));
  EXPECT_GE(c.late_replayed + kMayLose, static_cast<std::uint64_t>(late_sent_));
  EXPECT_EQ(c.rejected_too_old, 0U);
  const Score late = score(1.5, 5.0);
  print("camera (1/3 late) + shifts", late);
  ASSERT_GT(late.n, 250U);
  EXPECT_LT(late.trans_um, 0.5 * camera_rms_um());
  EXPECT_TRUE(late.all_positive_definite);
}

TEST_F(PoseFilterComponentTest, StaleCameraStopsTheOutputWithinStaleAfterAndItResumes) {
  start_filter();
  send_info();
  feed({0.0, 2.0, true, true, 0});
  feed({2.0, 3.5, false, true, 0});  // the marker is lost; the mosaic goes on
  feed({3.5, 5.0, true, true, 0});
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  stop_filter();
  const double last_camera_s = 1.963;  // 0.003 + 49 * 0.04
  const double first_again_s = 3.523;  // 0.003 + 88 * 0.04
  const std::vector<Received> gap = inbox_.between(stamp(last_camera_s), stamp(first_again_s));
  ASSERT_FALSE(gap.empty());
  const double stopped_after_s = t_of(gap.back().stamp_ns) - last_camera_s;
  const std::vector<Received> after = inbox_.between(stamp(first_again_s), stamp(5.0));
  ASSERT_FALSE(after.empty());
  const double resumed_after_s = t_of(after.front().stamp_ns) - first_again_s;
  std::printf("[pose_filter] stale: last /probe/pose %.3f s after the last camera pose, first again %.3f s after "
              "the camera returned\n",
              stopped_after_s, resumed_after_s);
  EXPECT_LE(stopped_after_s, kStaleAfterS + 0.1);
  EXPECT_GE(stopped_after_s, kStaleAfterS - 0.05);  // it did go on until then
  EXPECT_LT(resumed_after_s, 0.1);
  const Score resumed = score(4.0, 5.0);
  print("after resuming", resumed);
  EXPECT_GT(resumed.n, 80U);
  EXPECT_LT(resumed.trans_um, camera_rms_um());
}

TEST_F(PoseFilterComponentTest, BadParametersAreRefusedNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"rate_hz", "50"},          {"stale_after_s", "0.01"},      {"fusion", "kalman"},
      {"accel_psd_translation", "0"}, {"window_s", "-1"},         {"camera_position_sd_m", "0"},
      {"stale_after_s", "0.6"},   {"pcle_offset_psd", "1e-3"},   {"estimate_pcle_offset", "maybe"},
      {"pcle_gate_sigma", "-1"},
  };
  for (const auto& [key, value] : bad) {
    endoscan::core::Node node(*context_, "pose_filter", params({{key, value}}));
    try {
      endoscan::scan::PoseFilterComponent component(node, node.params());
      ADD_FAILURE() << key << ": " << value << " was accepted";
    } catch (const endoscan::core::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      std::printf("[pose_filter] %s: %s -> %s\n", key.c_str(), value.c_str(), e.what());
    }
  }
}

TEST_F(PoseFilterComponentTest, ConfigFileGivesEveryParameterAtItsDefault) {
  const std::filesystem::path file =
      std::filesystem::path(__FILE__).parent_path() / "../../../config/scan/pose_filter.yaml";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found (built from elsewhere)";
  endoscan::core::Params p = endoscan::core::ParameterFiles::load({file.string()}).for_node("pose_filter");
  endoscan::core::Node node(*context_, "pose_filter", p);
  endoscan::scan::PoseFilterComponent component(node, node.params());
  node.params().check_all_declared();  // no key in the file that the component does not know
  std::size_t checked = 0;
  for (const endoscan::core::ParamDescription& d : node.params().declarations()) {
    if (d.key == "use_sim_time" || d.key.rfind("qos_overrides.", 0) == 0) continue;  // the node's own
    ++checked;
    EXPECT_TRUE(node.params().has_value(d.key)) << d.key << " missing from " << file;
    EXPECT_EQ(d.value, d.default_value) << d.key;
  }
  EXPECT_EQ(checked, 18U);  // 15 filter options, rate_hz, stale_after_s, stats_period_s
}

}  // namespace
