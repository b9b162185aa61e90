#include "pose_filter_component.hpp"

#include "endoscan/geometry/pose_msgs.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace endoscan::scan {
namespace {

using Q = core::QosProfile;
const char* const kCameraTopic = "/probe/camera_pose_with_covariance";
const char* const kFrameId = "camera";

std::int64_t to_ns(double seconds) { return static_cast<std::int64_t>(std::llround(seconds * 1e9)); }

PoseFilterCounters operator+(const PoseFilterCounters& a, const PoseFilterCounters& b) {
  PoseFilterCounters s;
  s.camera_accepted = a.camera_accepted + b.camera_accepted;
  s.pcle_accepted = a.pcle_accepted + b.pcle_accepted;
  s.late_replayed = a.late_replayed + b.late_replayed;
  s.rejected_too_old = a.rejected_too_old + b.rejected_too_old;
  s.rejected_invalid = a.rejected_invalid + b.rejected_invalid;
  s.rejected_unknown_region = a.rejected_unknown_region + b.rejected_unknown_region;
  s.pcle_flagged_invalid = a.pcle_flagged_invalid + b.pcle_flagged_invalid;
  return s;
}

PoseFilterCounters operator-(const PoseFilterCounters& a, const PoseFilterCounters& b) {
  PoseFilterCounters d;
  d.camera_accepted = a.camera_accepted - b.camera_accepted;
  d.pcle_accepted = a.pcle_accepted - b.pcle_accepted;
  d.late_replayed = a.late_replayed - b.late_replayed;
  d.rejected_too_old = a.rejected_too_old - b.rejected_too_old;
  d.rejected_invalid = a.rejected_invalid - b.rejected_invalid;
  d.rejected_unknown_region = a.rejected_unknown_region - b.rejected_unknown_region;
  d.pcle_flagged_invalid = a.pcle_flagged_invalid - b.pcle_flagged_invalid;
  return d;
}

/// The filter's message without its "pose filter: " prefix, for "<node>: <key> ...".
std::string without_prefix(const std::string& message) {
  const std::string prefix = "pose filter: ";
  return message.rfind(prefix, 0) == 0 ? message.substr(prefix.size()) : message;
}

}  // namespace

core::Status camera_measurement_from_msg(const geometry_msgs::msg::PoseWithCovarianceStamped& msg,
                                         CameraPoseMeasurement* out) {
  Eigen::Isometry3d pose;
  if (core::Status s = geometry::from_pose_msg(msg.pose().pose(), &pose); !s) return s;
  out->stamp_ns = core::from_time_msg(msg.header().stamp());
  out->position_m = pose.translation();
  out->orientation = Eigen::Quaterniond(pose.linear());
  const auto& values = msg.pose().covariance();
  // All zeros is the usual "not given"; anything else goes to the filter, which checks it.
  out->has_covariance = std::any_of(values.begin(), values.end(), [](double v) { return v != 0.0; });
  for (std::size_t k = 0; k < values.size(); ++k) {
    out->covariance(static_cast<Eigen::Index>(k / 6), static_cast<Eigen::Index>(k % 6)) = values.at(k);
  }
  return core::Status::ok();
}

PoseFilterComponent::PoseFilterComponent(core::Node& node, const core::Params& params)
    : node_(node), last_summary_(std::chrono::steady_clock::now()) {
  if (core::Status s = filter_.configure(declare_filter_options(params)); !s) {
    throw core::ParameterError(params.node_name() + ": " + without_prefix(s.message()));
  }
  declare_component_options(params);
  pose_pub_ = node.create_publisher<geometry_msgs::msg::PoseWithCovarianceStamped>(
      "/probe/pose", Q::default_profile().with_depth(1));
  camera_sub_ = node.create_subscription<geometry_msgs::msg::PoseWithCovarianceStamped>(
      kCameraTopic, Q::sensor_data().with_depth(10),
      [this](const geometry_msgs::msg::PoseWithCovarianceStamped& m) { on_camera_pose(m); });
  shift_sub_ = node.create_subscription<endoscan_msgs::msg::MosaicShift>(
      "/mosaic/shift", Q::default_profile().with_depth(50),
      [this](const endoscan_msgs::msg::MosaicShift& m) { on_shift(m); });
  info_sub_ = node.create_subscription<endoscan_msgs::msg::MosaicInfo>(
      "/mosaic/info", Q::default_profile(), [this](const endoscan_msgs::msg::MosaicInfo& m) { on_info(m); });
  publish_timer_ = node.create_timer(1.0 / rate_hz_, [this] { publish_pose(); });
  stats_timer_ = node.create_timer(stats_period_s_, [this] { log_summary(); });
}

PoseFilterComponent::~PoseFilterComponent() = default;

PoseFilterOptions PoseFilterComponent::declare_filter_options(const core::Params& params) {
  PoseFilterOptions o;
  const std::string fusion = params.declare(
      "fusion", "sequential",
      "How a camera and a pCLE update in one step combine: sequential (measured better) or averaged (the paper's)",
      {"sequential", "averaged"});
  o.fusion = fusion == "averaged" ? FusionMode::kAveraged : FusionMode::kSequential;
  o.accel_psd_translation = params.declare("accel_psd_translation", o.accel_psd_translation,
                                           "Q: white-acceleration spectral density of the position, m^2/s^3",
                                           core::Range{0.0, 1.0});
  o.accel_psd_rotation = params.declare("accel_psd_rotation", o.accel_psd_rotation,
                                        "Q: white-acceleration spectral density of the Euler angles, rad^2/s^3",
                                        core::Range{0.0, 10.0});
  o.camera_position_sd_m = params.declare("camera_position_sd_m", o.camera_position_sd_m,
                                          "R_c: camera position sd per axis when a pose has no covariance, m",
                                          core::Range{0.0, 0.1});
  o.camera_orientation_sd_rad = params.declare("camera_orientation_sd_rad", o.camera_orientation_sd_rad,
                                               "R_c: camera orientation sd per Euler angle when a pose has no "
                                               "covariance, rad",
                                               core::Range{0.0, 1.0});
  o.pcle_position_sd_m = params.declare("pcle_position_sd_m", o.pcle_position_sd_m,
                                        "R_p: pCLE in-plane position sd per axis, m", core::Range{0.0, 0.01});
  declare_offset_and_timing(params, &o);
  return o;
}

void PoseFilterComponent::declare_offset_and_timing(const core::Params& params, PoseFilterOptions* o) {
  o->estimate_pcle_offset = params.declare("estimate_pcle_offset", o->estimate_pcle_offset,
                                           "Estimate each region's mosaic offset (drift, T_C^I origin error) as two "
                                           "extra states; false: the paper's 12 states");
  o->pcle_offset_initial_sd_m = params.declare("pcle_offset_initial_sd_m", o->pcle_offset_initial_sd_m,
                                               "Mosaic offset sd when a region starts, m", core::Range{0.0, 0.01});
  o->pcle_offset_psd = params.declare("pcle_offset_psd", o->pcle_offset_psd,
                                      "Mosaic offset random-walk spectral density, m^2/s", core::Range{0.0, 1e-6});
  o->pcle_gate_sigma = params.declare("pcle_gate_sigma", o->pcle_gate_sigma,
                                      "A pCLE innovation beyond this many sd is a mosaic jump: the offset takes it "
                                      "up, the position stays (0: no gate)",
                                      core::Range{0.0, 1000.0});
  o->initial_velocity_sd_mps = params.declare("initial_velocity_sd_mps", o->initial_velocity_sd_mps,
                                              "Velocity sd at initialisation, m/s", core::Range{0.0, 1.0});
  o->initial_rate_sd_radps = params.declare("initial_rate_sd_radps", o->initial_rate_sd_radps,
                                            "Euler rate sd at initialisation, rad/s", core::Range{0.0, 10.0});
  o->window_s = params.declare("window_s", o->window_s,
                               "History kept for late measurements; older ones are rejected and counted, s",
                               core::Range{0.01, 5.0});
  o->pair_tolerance_s = params.declare("pair_tolerance_s", o->pair_tolerance_s,
                                       "Averaged fusion: camera and pCLE stamps this close share a step, s",
                                       core::Range{0.0, 0.05});
  o->max_prediction_s = params.declare("max_prediction_s", o->max_prediction_s,
                                       "No estimate further than this past the newest measurement; a camera gap "
                                       "longer than this restarts the filter, s",
                                       core::Range{0.0, 10.0});
}

void PoseFilterComponent::declare_component_options(const core::Params& params) {
  rate_hz_ = params.declare("rate_hz", rate_hz_, "Rate of /probe/pose, Hz", core::Range{80.0, 1000.0});
  stale_after_s_ = params.declare("stale_after_s", stale_after_s_,
                                  "/probe/pose stops when the newest camera pose is older than this, s",
                                  core::Range{0.05, 5.0});
  stats_period_s_ = params.declare("stats_period_s", stats_period_s_,
                                   "Period of the one-line summary (rate, accepted, late, rejected), s",
                                   core::Range{0.1, 3600.0});
  if (stale_after_s_ > filter_.options().max_prediction_s) {
    throw core::ParameterError(params.node_name() + ": stale_after_s: must not exceed max_prediction_s (" +
                               std::to_string(filter_.options().max_prediction_s) +
                               " s), beyond which the filter gives no estimate");
  }
}

PoseFilterCounters PoseFilterComponent::counters() const { return outside_filter_ + filter_.counters(); }

void PoseFilterComponent::on_camera_pose(const geometry_msgs::msg::PoseWithCovarianceStamped& msg) {
  CameraPoseMeasurement m;
  if (core::Status s = camera_measurement_from_msg(msg, &m); !s) {
    ++outside_filter_.rejected_invalid;
    note_rejected(kCameraTopic, s);
    return;
  }
  const std::int64_t gap_ns = m.stamp_ns - newest_camera_ns_;
  if (newest_camera_ns_ >= 0 && gap_ns > to_ns(filter_.options().max_prediction_s)) restart_filter(gap_ns);
  if (core::Status s = filter_.add_camera(m); !s) {
    note_rejected(kCameraTopic, s);
    return;
  }
  newest_camera_ns_ = std::max(newest_camera_ns_, m.stamp_ns);
}

void PoseFilterComponent::restart_filter(std::int64_t gap_ns) {
  outside_filter_ = outside_filter_ + filter_.counters();
  filter_.reset();  // keeps the regions' T_C^I
  newest_camera_ns_ = -1;
  node_.log().info("no camera pose for {:.2f} s (more than max_prediction_s): the filter restarts from the next one",
                   1e-9 * static_cast<double>(gap_ns));
}

void PoseFilterComponent::on_shift(const endoscan_msgs::msg::MosaicShift& msg) {
  PcleShiftMeasurement m;
  m.stamp_ns = core::from_time_msg(msg.header().stamp());
  m.region_id = msg.region_id();
  m.x_um = msg.x_um();
  m.y_um = msg.y_um();
  m.valid = msg.valid();
  if (m.valid && regions_.count(m.region_id) == 0) {
    ++period_.no_origin;  // the region's first frames come before its T_C^I: expected
    ++dropped_by_region_[m.region_id];
    return;
  }
  if (core::Status s = filter_.add_pcle(m); !s) note_rejected("/mosaic/shift", s);
}

void PoseFilterComponent::on_info(const endoscan_msgs::msg::MosaicInfo& msg) {
  if (!msg.origin_pose_known()) return;
  Eigen::Isometry3d T_camera_mosaic;
  if (core::Status s = geometry::from_pose_msg(msg.origin_pose(), &T_camera_mosaic); !s) {
    note_rejected("/mosaic/info", s);
    return;
  }
  const auto known = regions_.find(msg.region_id());
  if (known != regions_.end() && known->second.isApprox(T_camera_mosaic, 1e-12)) return;  // repeated at 5 Hz
  if (core::Status s = filter_.set_region(msg.region_id(), T_camera_mosaic); !s) {
    note_rejected("/mosaic/info", s);
    return;
  }
  regions_[msg.region_id()] = T_camera_mosaic;
  const Eigen::Vector3d t_mm = 1e3 * T_camera_mosaic.translation();
  node_.log().info("region {}: T_C^I known, origin at ({:.2f}, {:.2f}, {:.2f}) mm in the camera frame; {} earlier "
                   "shifts of it were dropped",
                   msg.region_id(), t_mm.x(), t_mm.y(), t_mm.z(), dropped_by_region_[msg.region_id()]);
}

void PoseFilterComponent::note_rejected(const char* topic, const core::Status& status) {
  last_rejection_ = std::string(topic) + ": " + status.message();
  if (rejected_warned_) return;  // later ones are summed up in the summary line
  rejected_warned_ = true;
  node_.log().warn("{} message rejected: {}; further rejections are summed up every {} s", topic,
                   status.message(), stats_period_s_);
}

void PoseFilterComponent::publish_pose() {
  const std::int64_t now_ns = node_.now_ns();
  if (!filter_.initialized() || !fresh(now_ns)) return;
  PoseEstimate estimate;
  if (core::Status s = filter_.estimate_at(now_ns, &estimate); !s) {
    ++period_.estimate_failed;
    last_rejection_ = "estimate: " + s.message();
    return;
  }
  pose_msg_ = geometry::to_pose_with_covariance_stamped(estimate.pose, estimate.covariance, now_ns, kFrameId);
  pose_pub_->publish(pose_msg_);
  ++period_.published;
}

bool PoseFilterComponent::fresh(std::int64_t now_ns) {
  const std::int64_t age_ns = now_ns - newest_camera_ns_;
  const std::int64_t limit_ns = to_ns(stale_after_s_);
  // A camera clock far ahead of ours would look fresh forever: that is not fresh either.
  const bool is_fresh = newest_camera_ns_ >= 0 && age_ns <= limit_ns && age_ns >= -limit_ns;
  if (is_fresh && !publishing_) {
    node_.log().info("{} /probe/pose from fresh camera poses", stale_warned_ ? "resumed" : "publishing");
    publishing_ = true;
    stale_warned_ = false;
  } else if (!is_fresh && publishing_) {
    node_.log().warn("/probe/pose stopped: the newest {} is {:.3f} s old (stale_after_s {} s), so the servo's "
                     "watchdog holds the robot; is the marker tracking? it resumes on the next fresh pose",
                     kCameraTopic, 1e-9 * static_cast<double>(age_ns), stale_after_s_);
    publishing_ = false;
    stale_warned_ = true;
  }
  return is_fresh;
}

void PoseFilterComponent::log_summary() {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(now - last_summary_).count();
  last_summary_ = now;
  const PoseFilterCounters total = counters();
  const PoseFilterCounters d = total - last_summary_counters_;
  last_summary_counters_ = total;
  const PeriodStats p = period_;
  period_ = PeriodStats();
  if (d.camera_accepted + d.pcle_accepted + d.rejected_invalid + p.no_origin + p.published == 0) {
    node_.log().debug("no input in the last {:.1f} s", elapsed_s);
    return;
  }
  node_.log().info("{} /probe/pose in {:.1f} s ({:.1f} Hz){}; accepted {} camera + {} pCLE, {} late replayed; "
                   "rejected {} too old, {} invalid, {} unknown region; pCLE {} flagged invalid, {} before T_C^I; "
                   "{} mosaic jumps taken up by the offset since the filter started",
                   p.published, elapsed_s, elapsed_s > 0.0 ? static_cast<double>(p.published) / elapsed_s : 0.0,
                   publishing_ ? "" : " (stale)", d.camera_accepted, d.pcle_accepted, d.late_replayed,
                   d.rejected_too_old, d.rejected_invalid, d.rejected_unknown_region, d.pcle_flagged_invalid,
                   p.no_origin, filter_.pcle_jumps());
  const std::uint64_t problems = d.rejected_too_old + d.rejected_invalid + d.rejected_unknown_region + p.estimate_failed;
  if (problems > 0) {
    node_.log().warn("{} rejected measurements or failed estimates in the last {:.1f} s; newest: {}", problems,
                     elapsed_s, last_rejection_);
  }
}

}  // namespace endoscan::scan
