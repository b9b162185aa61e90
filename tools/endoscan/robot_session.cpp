#include "robot_session.hpp"

#include "endoscan/core/clock.hpp"
#include "endoscan/geometry/pose_msgs.hpp"

#include <chrono>
#include <thread>

namespace endoscan::cli {

/// What the subscriptions have seen, shared with the executor thread.
struct RobotSession::State {
  mutable std::mutex mutex;
  bool have_operating_state = false;
  std::string operating_state;
  bool is_homed = false;
  bool is_busy = false;
  int busy_edges = 0;  ///< is_busy false -> true transitions seen
  bool have_measured_cp = false;
  Eigen::Isometry3d measured_cp = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> measured_cp_log;  ///< while sampling
  std::vector<Eigen::Isometry3d> marker_log;       ///< while sampling
  bool sampling = false;
  std::string marker_state = "no status from marker_tracker yet";
  std::string marker_message;
  bool divot_engaged = false;  ///< as /sim/PSM1/divot_engaged last said
  std::shared_ptr<core::SubscriptionBase> state_sub, cp_sub, marker_sub, status_sub, divot_sub;
  std::shared_ptr<core::Publisher<crtk_msgs::msg::StringStamped>> state_command;
  std::shared_ptr<core::Publisher<geometry_msgs::msg::PoseStamped>> move_cp;
  std::shared_ptr<core::Publisher<std_msgs::msg::Bool>> divot;
};

namespace {

using Q = core::QosProfile;
constexpr double kPollS = 0.02;
constexpr double kNsPerS = 1e9;

void sleep_s(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(seconds)); }

}  // namespace

Eigen::Isometry3d mean_pose(const std::vector<Eigen::Isometry3d>& poses) {
  Eigen::Isometry3d mean = Eigen::Isometry3d::Identity();
  if (poses.empty()) return mean;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector4d quaternion_sum = Eigen::Vector4d::Zero();
  const Eigen::Quaterniond first(poses.front().linear());
  for (const Eigen::Isometry3d& pose : poses) {
    translation += pose.translation();
    Eigen::Quaterniond q(pose.linear());
    if (q.dot(first) < 0.0) q.coeffs() *= -1.0;  // q and -q are one rotation: add like with like
    quaternion_sum += q.coeffs();
  }
  mean.translation() = translation / static_cast<double>(poses.size());
  mean.linear() = Eigen::Quaterniond(quaternion_sum.normalized()).toRotationMatrix();
  return mean;
}

RobotSession::RobotSession(RobotSessionOptions options)
    : options_(options), state_(std::make_unique<State>()) {}

RobotSession::~RobotSession() {
  if (node_) node_->stop();
  // Every entity goes before the node and the participant that made it.
  state_.reset();
  node_.reset();
  context_.reset();
}

core::Status RobotSession::open(const std::string& name) {
  core::ContextOptions context_options;
  context_options.participant_name = name;
  core::Status status = core::ContextOptions::from_environment(&context_options);
  if (status) status = core::Context::create(context_options, &context_);
  if (!status) return status;
  node_ = std::make_unique<core::Node>(*context_, name, core::Params());
  subscribe();
  node_->start();
  return core::Status::ok();
}

void RobotSession::subscribe() {
  State& s = *state_;
  s.state_sub = node_->create_subscription<crtk_msgs::msg::OperatingState>(
      "/PSM1/operating_state", Q::latched(), [&s](const crtk_msgs::msg::OperatingState& m) {
        std::lock_guard<std::mutex> lock(s.mutex);
        if (m.is_busy() && !s.is_busy) ++s.busy_edges;
        s.have_operating_state = true;
        s.operating_state = m.state();
        s.is_homed = m.is_homed();
        s.is_busy = m.is_busy();
      });
  s.cp_sub = node_->create_subscription<geometry_msgs::msg::PoseStamped>(
      "/PSM1/measured_cp", Q::default_profile(), [&s](const geometry_msgs::msg::PoseStamped& m) {
        Eigen::Isometry3d pose;
        if (!geometry::from_pose_msg(m.pose(), &pose)) return;
        std::lock_guard<std::mutex> lock(s.mutex);
        s.have_measured_cp = true;
        s.measured_cp = pose;
        if (s.sampling) s.measured_cp_log.push_back(pose);
      });
  s.marker_sub = node_->create_subscription<geometry_msgs::msg::PoseStamped>(
      "/probe/marker_pose", Q::sensor_data(), [&s](const geometry_msgs::msg::PoseStamped& m) {
        Eigen::Isometry3d pose;
        if (!geometry::from_pose_msg(m.pose(), &pose)) return;
        std::lock_guard<std::mutex> lock(s.mutex);
        if (s.sampling) s.marker_log.push_back(pose);
      });
  s.status_sub = node_->create_subscription<endoscan_msgs::msg::MarkerStatus>(
      "/probe/marker_status", Q::default_profile(), [&s](const endoscan_msgs::msg::MarkerStatus& m) {
        std::lock_guard<std::mutex> lock(s.mutex);
        s.marker_state = m.state();
        s.marker_message = m.message();
      });
  s.divot_sub = node_->create_subscription<std_msgs::msg::Bool>(
      "/sim/PSM1/divot_engaged", Q::latched(), [&s](const std_msgs::msg::Bool& m) {
        std::lock_guard<std::mutex> lock(s.mutex);
        s.divot_engaged = m.data();
      });
  s.divot = node_->create_publisher<std_msgs::msg::Bool>("/sim/PSM1/divot", Q::default_profile());
  s.state_command = node_->create_publisher<crtk_msgs::msg::StringStamped>("/PSM1/state_command", Q::default_profile());
  s.move_cp = node_->create_publisher<geometry_msgs::msg::PoseStamped>("/PSM1/move_cp", Q::command());
}

core::Status RobotSession::wait_for(const std::string& what, double timeout_s,
                                    const std::function<bool()>& done) const {
  const std::int64_t deadline_ns = core::steady_ns() + static_cast<std::int64_t>(timeout_s * kNsPerS);
  while (core::steady_ns() < deadline_ns) {
    if (done()) return core::Status::ok();
    {
      std::lock_guard<std::mutex> lock(state_->mutex);
      if (state_->operating_state == "FAULT") {
        return core::Status::error("the arm is in FAULT while waiting for " + what +
                                   ": see the PSM's error topic, then re-enable and home it");
      }
    }
    sleep_s(kPollS);
  }
  return core::Status::error("timed out after " + std::to_string(timeout_s) + " s waiting for " + what);
}

core::Status RobotSession::send_state_command(const std::string& command) {
  if (core::Status s = wait_for("a subscriber of /PSM1/state_command", options_.connect_timeout_s,
                                [this] { return state_->state_command->matched_count() > 0; });
      !s) {
    return s;
  }
  crtk_msgs::msg::StringStamped msg;
  msg.header().stamp(core::to_time_msg(node_->now_ns()));
  msg.string(command);
  state_->state_command->publish(msg);
  return core::Status::ok();
}

core::Status RobotSession::enable_and_home() {
  State& s = *state_;
  auto have = [&s] {
    std::lock_guard<std::mutex> lock(s.mutex);
    return s.have_operating_state && s.have_measured_cp;
  };
  if (core::Status w = wait_for("/PSM1/operating_state and /PSM1/measured_cp (is the sim or the dVRK running?)",
                                options_.connect_timeout_s, have);
      !w) {
    return w;
  }
  auto ready = [&s] {
    std::lock_guard<std::mutex> lock(s.mutex);
    return s.operating_state == "ENABLED" && s.is_homed && !s.is_busy;
  };
  if (ready()) return core::Status::ok();
  if (core::Status c = send_state_command("enable"); !c) return c;
  if (core::Status c = send_state_command("home"); !c) return c;
  return wait_for("the arm to be ENABLED and homed", options_.connect_timeout_s, ready);
}

core::Status RobotSession::move_to(const Eigen::Isometry3d& T_base_ee) {
  State& s = *state_;
  int edges_before = 0;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    edges_before = s.busy_edges;
  }
  if (core::Status w = wait_for("a subscriber of /PSM1/move_cp", options_.connect_timeout_s,
                                [&s] { return s.move_cp->matched_count() > 0; });
      !w) {
    return w;
  }
  s.move_cp->publish(geometry::to_pose_stamped(T_base_ee, node_->now_ns(), "PSM1_base"));
  // The dVRK reports every move_cp as busy then idle (even a null move): wait for both.
  return wait_for("move_cp to finish", options_.move_timeout_s, [&s, edges_before] {
    std::lock_guard<std::mutex> lock(s.mutex);
    return s.busy_edges > edges_before && !s.is_busy;
  });
}

core::Status RobotSession::sample(Eigen::Isometry3d* T_base_ee, Eigen::Isometry3d* T_camera_marker) {
  State& s = *state_;
  sleep_s(options_.settle_s);
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.marker_log.clear();
    s.measured_cp_log.clear();
    s.sampling = true;
  }
  const int wanted = options_.samples_per_pose;
  const core::Status got = wait_for("marker poses", options_.sample_timeout_s, [&s, wanted] {
    std::lock_guard<std::mutex> lock(s.mutex);
    return static_cast<int>(s.marker_log.size()) >= wanted;
  });
  std::lock_guard<std::mutex> lock(s.mutex);
  s.sampling = false;
  if (!got) {
    return core::Status::error("the marker is not tracked here (" + s.marker_state +
                               (s.marker_message.empty() ? "" : ": " + s.marker_message) +
                               "); is marker_tracker running and the marker in view?");
  }
  *T_camera_marker = mean_pose(s.marker_log);
  *T_base_ee = s.measured_cp_log.empty() ? s.measured_cp : mean_pose(s.measured_cp_log);
  return core::Status::ok();
}

core::Status RobotSession::engage_divot(bool* offered) {
  *offered = wait_for("a subscriber of /sim/PSM1/divot", options_.divot_discovery_s,
                      [this] { return state_->divot->matched_count() > 0; })
                 .is_ok();
  return *offered ? set_divot(true) : core::Status::ok();
}

core::Status RobotSession::release_divot() { return set_divot(false); }

core::Status RobotSession::set_divot(bool engaged) {
  std_msgs::msg::Bool msg;
  msg.data(engaged);
  state_->divot->publish(msg);
  State& s = *state_;
  return wait_for(engaged ? "the sim to seat the tip in its divot" : "the sim to lift the tip out of its divot",
                  options_.connect_timeout_s, [&s, engaged] {
                    std::lock_guard<std::mutex> lock(s.mutex);
                    return s.divot_engaged == engaged;
                  });
}

core::Status RobotSession::measured_cp(Eigen::Isometry3d* T_base_ee) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  if (!state_->have_measured_cp) return core::Status::error("no /PSM1/measured_cp received");
  *T_base_ee = state_->measured_cp;
  return core::Status::ok();
}

}  // namespace endoscan::cli
