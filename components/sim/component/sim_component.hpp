#pragma once
/// @file sim_component.hpp
/// The simulator as a component: publishes exactly what the real devices would.

#include "endoscan/core/component.hpp"
#include "endoscan/sim/frame_server.hpp"
#include "endoscan/sim/world.hpp"
#include "scenario.hpp"

#include <atomic>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <thread>

namespace endoscan::sim {

/// One process, one world. A world thread advances simulated time in fixed ticks and, at each
/// device's rate, publishes what the device would: the stereo laparoscope (/stereo/...), the
/// dVRK PSM's CRTK topics (/PSM1/...) and /tf, and endomicroscope frames on its TCP frame
/// server (as the real one serves them; pcle_bridge turns them into /pcle/image). It alone
/// publishes ground truth, under /sim/truth/..., and /clock, so other components can run on
/// simulated time faster or slower than real time. Commands arrive on the executor thread and
/// are queued for the world thread, which owns the World. Sim only, for the pivot calibration:
/// /sim/PSM1/divot (std_msgs/Bool) seats the probe's true tip in a divot where it is (true) or
/// lifts it out (false), see PsmSim::engage_divot; /sim/PSM1/divot_engaged (latched) says which.
class SimComponent : public core::Component {
 public:
  SimComponent(core::Node& node, const core::Params& params);
  ~SimComponent() override;

  std::uint16_t pcle_port() const { return frame_server_->port(); }

 private:
  struct Publishers;
  void create_publishers();
  void create_subscriptions();
  void run();
  void tick(std::uint64_t tick_index);
  void apply_commands();
  void publish_psm();
  void publish_operating_state();
  void publish_divot_state();
  void publish_tf();
  void publish_stereo();
  void publish_pcle(std::uint64_t frame_index);
  void publish_truth();
  void publish_clock();
  void publish_camera_info();
  void post_command(std::function<void(World&)> command);
  bool due(double rate_hz, std::uint64_t tick_index) const;

  core::Node& node_;
  SimRates rates_;
  std::unique_ptr<World> world_;
  std::unique_ptr<FrameServer> frame_server_;
  std::unique_ptr<Publishers> pub_;
  std::vector<std::shared_ptr<core::SubscriptionBase>> subscriptions_;
  std::mutex commands_mutex_;
  std::deque<std::function<void(World&)>> commands_;
  std::int64_t start_time_ns_ = 0;
  std::int64_t sim_time_ns_ = 0;
  bool divot_published_ = false;  ///< the last /sim/PSM1/divot_engaged sent
  std::uint64_t pcle_frames_ = 0;  ///< frames served, the frame protocol's sequence
  Pose last_tip_camera_ = Pose::Identity();
  Pose tip_at_last_camera_frame_ = Pose::Identity();
  std::mt19937 tracker_random_{7};
  std::atomic<bool> running_{true};
  std::thread thread_;
};

}  // namespace endoscan::sim
