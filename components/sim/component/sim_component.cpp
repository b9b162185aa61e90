#include "sim_component.hpp"

#include "ros_conversions.hpp"

#include "endoscan/core/logging.hpp"

#include <chrono>
#include <cmath>

namespace endoscan::sim {
namespace {

constexpr double kTickHz = 400.0;  // a common multiple of every device rate we use
constexpr std::int64_t kTickNs = 2'500'000;
constexpr double kTickS = 1.0 / kTickHz;
const char* const kBaseFrame = "PSM1_base";
constexpr std::chrono::milliseconds kMaxLag{100};

using PoseStamped = geometry_msgs::msg::PoseStamped;

}  // namespace

struct SimComponent::Publishers {
  std::shared_ptr<core::Publisher<PoseStamped>> measured_cp, setpoint_cp;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::JointState>> measured_js;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::OperatingState>> operating_state;
  std::shared_ptr<core::Publisher<std_msgs::msg::String>> error, warning, status;
  std::shared_ptr<core::Publisher<tf2_msgs::msg::TFMessage>> tf;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::Image>> left, right, truth_depth;
  std::shared_ptr<core::Publisher<sensor_msgs::msg::CameraInfo>> left_info, right_info;
  std::shared_ptr<core::Publisher<rosgraph_msgs::msg::Clock>> clock;
  std::shared_ptr<core::Publisher<PoseStamped>> truth_tip, truth_marker, truth_ee, truth_tracker;
  std::shared_ptr<core::Publisher<std_msgs::msg::Bool>> divot_engaged;
};

SimComponent::SimComponent(core::Node& node, const core::Params& params) : node_(node) {
  const WorldConfig config = declare_scenario(params, &rates_);
  node.log().info("building the world (tissue '{}', {:.0f} mm away)",
                  params.declare("tissue.texture", "fibrous", ""),
                  config.T_camera_tissue.translation().z() * 1e3);
  world_ = std::make_unique<World>(config);
  FrameServerConfig server;
  server.port = static_cast<std::uint16_t>(rates_.pcle_port);
  frame_server_ = std::make_unique<FrameServer>(server);
  pub_ = std::make_unique<Publishers>();
  create_publishers();
  create_subscriptions();
  start_time_ns_ = core::Clock().now_ns();
  sim_time_ns_ = start_time_ns_;
  publish_camera_info();
  publish_operating_state();
  publish_divot_state();
  node.log().info("endomicroscope frame server on 127.0.0.1:{}; {}x real time",
                  frame_server_->port(), rates_.real_time_factor);
  thread_ = std::thread([this] { run(); });
}

SimComponent::~SimComponent() {
  running_.store(false);
  if (thread_.joinable()) thread_.join();
  frame_server_->stop();
}

void SimComponent::create_publishers() {
  using Q = core::QosProfile;
  auto& n = node_;
  const Q psm = Q::default_profile().with_depth(100);
  pub_->measured_cp = n.create_publisher<PoseStamped>("/PSM1/measured_cp", psm);
  pub_->setpoint_cp = n.create_publisher<PoseStamped>("/PSM1/setpoint_cp", psm);
  pub_->measured_js = n.create_publisher<sensor_msgs::msg::JointState>("/PSM1/measured_js", psm);
  pub_->operating_state =
      n.create_publisher<crtk_msgs::msg::OperatingState>("/PSM1/operating_state", Q::latched());
  pub_->error = n.create_publisher<std_msgs::msg::String>("/PSM1/error", Q::default_profile());
  pub_->warning = n.create_publisher<std_msgs::msg::String>("/PSM1/warning", Q::default_profile());
  pub_->status = n.create_publisher<std_msgs::msg::String>("/PSM1/status", Q::default_profile());
  pub_->tf = n.create_publisher<tf2_msgs::msg::TFMessage>("/tf", Q::default_profile().with_depth(100));
  pub_->left = n.create_publisher<sensor_msgs::msg::Image>("/stereo/left/image_raw", Q::sensor_data());
  pub_->right = n.create_publisher<sensor_msgs::msg::Image>("/stereo/right/image_raw", Q::sensor_data());
  pub_->left_info = n.create_publisher<sensor_msgs::msg::CameraInfo>("/stereo/left/camera_info", Q::latched());
  pub_->right_info = n.create_publisher<sensor_msgs::msg::CameraInfo>("/stereo/right/camera_info", Q::latched());
  pub_->clock = n.create_publisher<rosgraph_msgs::msg::Clock>("/clock", Q::sensor_data().with_depth(1));
  pub_->truth_tip = n.create_publisher<PoseStamped>("/sim/truth/probe_tip", Q::default_profile());
  pub_->truth_marker = n.create_publisher<PoseStamped>("/sim/truth/marker", Q::default_profile());
  pub_->truth_ee = n.create_publisher<PoseStamped>("/sim/truth/end_effector", Q::default_profile());
  pub_->truth_tracker = n.create_publisher<PoseStamped>("/sim/truth/optical_tracker", Q::default_profile());
  pub_->truth_depth = n.create_publisher<sensor_msgs::msg::Image>("/sim/truth/left_depth", Q::latched());
  pub_->divot_engaged = n.create_publisher<std_msgs::msg::Bool>("/sim/PSM1/divot_engaged", Q::latched());
}

void SimComponent::create_subscriptions() {
  auto pose_command = [this](bool servo) {
    return [this, servo](const PoseStamped& msg) {
      const auto& p = msg.pose().position();
      const auto& o = msg.pose().orientation();
      const Vec3 position(p.x(), p.y(), p.z());
      const Eigen::Vector4d quaternion(o.x(), o.y(), o.z(), o.w());
      post_command([servo, position, quaternion](World& world) {
        if (servo) world.psm().servo_cp(position, quaternion);
        else world.psm().move_cp(position, quaternion);
      });
    };
  };
  const auto command_qos = core::QosProfile::command();
  subscriptions_.push_back(node_.create_subscription<PoseStamped>(
      "/PSM1/servo_cp", command_qos, std::function<void(const PoseStamped&)>(pose_command(true))));
  subscriptions_.push_back(node_.create_subscription<PoseStamped>(
      "/PSM1/move_cp", command_qos, std::function<void(const PoseStamped&)>(pose_command(false))));
  subscriptions_.push_back(node_.create_subscription<crtk_msgs::msg::StringStamped>(
      "/PSM1/state_command", core::QosProfile::default_profile(),
      std::function<void(const crtk_msgs::msg::StringStamped&)>(
          [this](const crtk_msgs::msg::StringStamped& msg) {
            const std::string& command = msg.string();
            post_command([command](World& world) { world.psm().state_command(command); });
          })));
  // Sim only (a real dVRK has no such topic): true seats the tip in a divot where it is, false lifts it.
  subscriptions_.push_back(node_.create_subscription<std_msgs::msg::Bool>(
      "/sim/PSM1/divot", core::QosProfile::default_profile(),
      std::function<void(const std_msgs::msg::Bool&)>([this](const std_msgs::msg::Bool& msg) {
        const bool engage = msg.data();
        post_command([engage](World& world) {
          if (engage) world.psm().engage_divot(world.T_ee_tip().translation());
          else world.psm().release_divot();
        });
      })));
}

void SimComponent::post_command(std::function<void(World&)> command) {
  std::lock_guard<std::mutex> lock(commands_mutex_);
  commands_.push_back(std::move(command));
}

void SimComponent::apply_commands() {
  std::deque<std::function<void(World&)>> pending;
  {
    std::lock_guard<std::mutex> lock(commands_mutex_);
    pending.swap(commands_);
  }
  for (auto& command : pending) command(*world_);
}

bool SimComponent::due(double rate_hz, std::uint64_t tick_index) const {
  const auto period = static_cast<std::uint64_t>(std::max(1.0, std::round(kTickHz / rate_hz)));
  return tick_index % period == 0;
}

void SimComponent::run() {
  auto wall_start = std::chrono::steady_clock::now();
  auto last_report = wall_start;
  const auto first_wall = wall_start;
  std::int64_t sim_at_report_ns = sim_time_ns_;
  for (std::uint64_t tick_index = 1; running_.load(); ++tick_index) {
    try {
      tick(tick_index);
    } catch (const std::exception& error) {
      node_.log().error("simulation step failed: {} (the world keeps running)", error.what());
    }
    const auto sim_elapsed = std::chrono::nanoseconds(sim_time_ns_ - start_time_ns_);
    const auto target = wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                         sim_elapsed / rates_.real_time_factor);
    const auto now = std::chrono::steady_clock::now();
    if (target > now) std::this_thread::sleep_until(target);
    // After a stall, run on from here rather than fast-forwarding to catch up: a burst of
    // simulated time would look like a clock jump to every component on /clock.
    if (now - target > kMaxLag) wall_start += now - target;
    if (now - last_report > std::chrono::seconds(10)) {
      // Over the last period, not since the start: wall_start moves on after each stall, so
      // a ratio since the start would read 1x however far behind a loaded machine falls.
      const double period_wall_s = std::chrono::duration<double>(now - last_report).count();
      const double period_sim_s = static_cast<double>(sim_time_ns_ - sim_at_report_ns) * 1e-9;
      node_.log().info("simulated {:.1f} s in {:.1f} s ({:.2f}x real time over the last {:.0f} s)",
                       static_cast<double>(sim_elapsed.count()) * 1e-9,
                       std::chrono::duration<double>(now - first_wall).count(), period_sim_s / period_wall_s,
                       period_wall_s);
      last_report = now;
      sim_at_report_ns = sim_time_ns_;
    }
  }
}

void SimComponent::tick(std::uint64_t tick_index) {
  sim_time_ns_ += kTickNs;
  apply_commands();
  world_->step(kTickS);
  if (world_->psm().take_operating_state_changed()) publish_operating_state();
  if (world_->psm().divot_engaged() != divot_published_) publish_divot_state();
  if (due(rates_.clock_hz, tick_index)) publish_clock();
  if (due(rates_.psm_hz, tick_index)) {
    publish_psm();
    publish_truth();
  }
  if (due(rates_.tf_hz, tick_index)) publish_tf();
  // The frame server's contract: sequence +1 per frame (gaps mean frames dropped for a slow client).
  if (due(rates_.pcle_hz, tick_index)) publish_pcle(pcle_frames_++);
  if (due(rates_.camera_hz, tick_index)) publish_stereo();
}

void SimComponent::publish_psm() {
  PsmSim& psm = world_->psm();
  pub_->measured_cp->publish(to_pose_stamped(psm.measured_cp(), sim_time_ns_, kBaseFrame));
  pub_->setpoint_cp->publish(to_pose_stamped(psm.setpoint_cp(), sim_time_ns_, kBaseFrame));
  pub_->measured_js->publish(to_joint_state(psm.measured_js(), sim_time_ns_));
  for (const auto& event : psm.take_events()) {
    std_msgs::msg::String text;
    text.data(event.message);
    auto& target = event.level == PsmEvent::Level::kError     ? pub_->error
                   : event.level == PsmEvent::Level::kWarning ? pub_->warning
                                                              : pub_->status;
    target->publish(text);
    node_.log().info("PSM1: {}", event.message);
  }
}

void SimComponent::publish_operating_state() {
  crtk_msgs::msg::OperatingState state;
  state.header().stamp(core::to_time_msg(sim_time_ns_));
  state.state(to_string(world_->psm().operating_state()));
  state.is_homed(world_->psm().is_homed());
  state.is_busy(world_->psm().is_busy());
  pub_->operating_state->publish(state);
}

void SimComponent::publish_divot_state() {
  divot_published_ = world_->psm().divot_engaged();
  std_msgs::msg::Bool engaged;
  engaged.data(divot_published_);
  pub_->divot_engaged->publish(engaged);
}

void SimComponent::publish_tf() {
  tf2_msgs::msg::TFMessage tf;
  tf.transforms().push_back(
      to_transform(world_->psm().measured_cp(), sim_time_ns_, kBaseFrame, "PSM1"));
  pub_->tf->publish(tf);
}

void SimComponent::publish_stereo() {
  const StereoFrame frame = world_->render_stereo(tip_at_last_camera_frame_);
  tip_at_last_camera_frame_ = world_->T_camera_tip();
  pub_->left->publish(to_image(frame.left_bgr, sim_time_ns_, "camera"));
  pub_->right->publish(to_image(frame.right_bgr, sim_time_ns_, "camera_right"));
}

void SimComponent::publish_pcle(std::uint64_t frame_index) {
  const Pose tip = world_->T_camera_tip();
  const Vec3 velocity =
      (tip.translation() - last_tip_camera_.translation()) * rates_.pcle_hz;
  last_tip_camera_ = tip;
  frame_server_->publish(world_->render_pcle(velocity, frame_index), frame_index, sim_time_ns_);
}

void SimComponent::publish_truth() {
  pub_->truth_tip->publish(to_pose_stamped(world_->T_camera_tip(), sim_time_ns_, "camera"));
  pub_->truth_marker->publish(to_pose_stamped(world_->T_camera_marker(), sim_time_ns_, "camera"));
  pub_->truth_ee->publish(to_pose_stamped(world_->T_camera_ee(), sim_time_ns_, "camera"));
  pub_->truth_tracker->publish(
      to_pose_stamped(world_->tracked_tip(tracker_random_), sim_time_ns_, "camera"));
}

void SimComponent::publish_clock() {
  rosgraph_msgs::msg::Clock clock;
  clock.clock(core::to_time_msg(sim_time_ns_));
  pub_->clock->publish(clock);
}

void SimComponent::publish_camera_info() {
  pub_->left_info->publish(to_camera_info(world_->camera().left_info, sim_time_ns_, "camera"));
  pub_->right_info->publish(
      to_camera_info(world_->camera().right_info, sim_time_ns_, "camera_right"));
  pub_->truth_depth->publish(to_image(world_->render_tissue_depth(), sim_time_ns_, "camera"));
}

}  // namespace endoscan::sim
