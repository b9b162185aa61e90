#include "mosaicker_component.hpp"

#include "endoscan/geometry/pose_msgs.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace endoscan::pcle {
namespace {

using Q = core::QosProfile;
constexpr double kPi = 3.14159265358979323846;

/// "dark 12, jump 1": the invalid frames of a period by reason.
std::string invalid_reasons(const std::array<std::uint64_t, kMosaicStatuses>& by_status) {
  std::string out;
  for (std::size_t k = 0; k < by_status.size(); ++k) {
    const auto status = static_cast<MosaicStatus>(k);
    if (by_status.at(k) == 0 || status == MosaicStatus::kOk || status == MosaicStatus::kFirstFrame ||
        status == MosaicStatus::kRelocalised || status == MosaicStatus::kPlaced) {
      continue;
    }
    if (!out.empty()) out += ", ";
    out += std::string(to_string(status)) + " " + std::to_string(by_status.at(k));
  }
  return out.empty() ? "none" : out;
}

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

/// Region ids come from requests: keep file names to one harmless path component.
std::string file_safe(const std::string& id) {
  std::string out = id;
  for (char& c : out) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
    if (!ok) c = '_';
  }
  return out;
}

void emit_pose(YAML::Emitter& out, const Eigen::Isometry3d& pose) {
  const Eigen::Vector3d t = pose.translation();
  const Eigen::Quaterniond q(pose.rotation());
  out << YAML::Key << "origin_pose" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "position_m" << YAML::Value << YAML::Flow << YAML::BeginSeq << t.x() << t.y() << t.z()
      << YAML::EndSeq;
  out << YAML::Key << "orientation_xyzw" << YAML::Value << YAML::Flow << YAML::BeginSeq << q.x() << q.y() << q.z()
      << q.w() << YAML::EndSeq;
  out << YAML::EndMap;
}

void reduce_mono16(const sensor_msgs::msg::Image& msg, cv::Mat* buffer) {
  buffer->create(static_cast<int>(msg.height()), static_cast<int>(msg.width()), CV_8UC1);
  // The high byte of each sample: byte 1 of a little-endian pair, byte 0 of a big-endian one.
  const std::size_t high = msg.is_bigendian() != 0 ? 0 : 1;
  for (int y = 0; y < buffer->rows; ++y) {
    const std::uint8_t* in = msg.data().data() + static_cast<std::size_t>(y) * msg.step();
    auto* row = buffer->ptr<std::uint8_t>(y);
    for (int x = 0; x < buffer->cols; ++x) row[x] = in[2 * static_cast<std::size_t>(x) + high];
  }
}

}  // namespace

core::Status image_msg_to_mono8(const sensor_msgs::msg::Image& msg, cv::Mat* buffer, cv::Mat* out) {
  const std::string& encoding = msg.encoding();
  if (encoding != "mono8" && encoding != "mono16") {
    return core::Status::error("encoding " + (encoding.empty() ? std::string("(empty)") : encoding) +
                               " is neither mono8 nor mono16: is /pcle/image the endomicroscope's grey image "
                               "(pcle_bridge)?");
  }
  const std::size_t bytes_per_px = encoding == "mono8" ? 1 : 2;
  const std::size_t step = msg.step();
  if (msg.width() == 0 || msg.height() == 0 || step < msg.width() * bytes_per_px ||
      msg.data().size() < step * msg.height()) {
    return core::Status::error("image " + std::to_string(msg.width()) + "x" + std::to_string(msg.height()) +
                               " with step " + std::to_string(step) + " does not fit its " +
                               std::to_string(msg.data().size()) + " data bytes: a broken publisher");
  }
  if (bytes_per_px == 2) {
    reduce_mono16(msg, buffer);
    *out = *buffer;
    return core::Status::ok();
  }
  // A view: Mosaicker only reads the frame, the const_cast never writes.
  *out = cv::Mat(static_cast<int>(msg.height()), static_cast<int>(msg.width()), CV_8UC1,
                 const_cast<std::uint8_t*>(msg.data().data()), step);
  return core::Status::ok();
}

MosaickerComponent::MosaickerComponent(core::Node& node, const core::Params& params)
    : node_(node), mosaicker_(declare_options(params)), last_summary_(std::chrono::steady_clock::now()) {
  declare_outputs(params);
  shift_pub_ = node.create_publisher<endoscan_msgs::msg::MosaicShift>("/mosaic/shift", Q::default_profile().with_depth(50));
  image_pub_ = node.create_publisher<sensor_msgs::msg::Image>("/mosaic/image", Q::sensor_data());
  info_pub_ = node.create_publisher<endoscan_msgs::msg::MosaicInfo>("/mosaic/info", Q::default_profile());
  image_sub_ = node.create_subscription<sensor_msgs::msg::Image>(
      // 0.8 s at 80 Hz: frames that arrive while the canvas grows (up to 0.7 s) wait, not drop.
      "/pcle/image", Q::sensor_data().with_depth(64), [this](const sensor_msgs::msg::Image& m) { on_image(m); });
  request_sub_ = node.create_subscription<endoscan_msgs::msg::ScanRequest>(
      "/scan/request", Q::default_profile(), [this](const endoscan_msgs::msg::ScanRequest& m) { on_request(m); });
  status_sub_ = node.create_subscription<endoscan_msgs::msg::ScanStatus>(
      "/scan/status", Q::default_profile(), [this](const endoscan_msgs::msg::ScanStatus& m) { on_status(m); });
  pose_sub_ = node.create_subscription<geometry_msgs::msg::PoseStamped>(
      "/probe/camera_pose", Q::sensor_data().with_depth(50),  // 2 s: a stall must not lose the track
      [this](const geometry_msgs::msg::PoseStamped& m) { on_camera_pose(m); });
  publish_timer_ = node.create_timer(1.0 / image_rate_hz_, [this] { publish_mosaic(); });
  stats_timer_ = node.create_timer(stats_period_s_, [this] { log_summary(); });
  start_region(region_id_);
}

// The host stops the executor before destroying the component: no callback runs any more.
MosaickerComponent::~MosaickerComponent() {
  try {
    close_region();
  } catch (const std::exception& e) {
    node_.log().error("closing region {} on stop failed: {}", region_id_, e.what());
  }
}

MosaickerOptions MosaickerComponent::declare_options(const core::Params& params) {
  MosaickerOptions o;
  o.fov_um = params.declare("fov_um", o.fov_um, "pCLE field of view across the frame width, um (sets um per pixel)",
                            core::Range{10.0, 5000.0});
  o.frame_width_px = params.declare("frame_width_px", o.frame_width_px,
                                    "Expected /pcle/image width; other sizes are rejected, px", core::Range{128, 4096});
  o.frame_height_px = params.declare("frame_height_px", o.frame_height_px,
                                     "Expected /pcle/image height; other sizes are rejected, px", core::Range{128, 4096});
  o.drift_correction = params.declare("drift_correction", o.drift_correction,
                                      "Correct accumulated drift where the path comes back near earlier frames");
  o.max_shift_px = params.declare("max_shift_px", o.max_shift_px,
                                  "A frame farther than this from the predicted motion is a jump (rejected), px",
                                  core::Range{1.0, 200.0});
  o.lost_search_px = params.declare("lost_search_px", o.lost_search_px,
                                    "Search radius for the first frame after an unusable one, px", core::Range{4, 200});
  o.lost_min_ncc = params.declare("lost_min_ncc", o.lost_min_ncc,
                                  "NCC the first frame after an unusable one needs to register (else it is placed "
                                  "by the camera's track, or rejected)",
                                  core::Range{0.0, 1.0});
  o.estimate_pull = params.declare("camera_pull", o.estimate_pull,
                                   "Share of its distance to the camera's track (+ offset) by which each "
                                   "registered frame moves toward it (0: registration alone between gaps)",
                                   core::Range{0.0, 1.0});
  o.max_frame_gap_ns = static_cast<std::int64_t>(
      1e6 * params.declare("max_frame_gap_ms", 1e-6 * static_cast<double>(o.max_frame_gap_ns),
                           "A frame stamped this much after the previous one is taken as after a lost one, ms",
                           core::Range{1.0, 10000.0}));
  o.registrar.edge_coherence = params.declare("edge_coherence", o.registrar.edge_coherence,
                                              "Structure-tensor coherence from which a frame shows a lone edge, "
                                              "registered across it only (above 1: off)",
                                              core::Range{0.0, 2.0});
  o.registrar.min_ncc = params.declare("min_ncc", o.registrar.min_ncc,
                                       "A lower NCC peak is low confidence (frame rejected)", core::Range{0.0, 1.0});
  o.registrar.search_px = params.declare("search_px", o.registrar.search_px,
                                         "Search radius around the predicted shift, px", core::Range{2, 128});
  o.registrar.min_mean_dn = params.declare("dark_mean_dn", o.registrar.min_mean_dn,
                                           "A frame darker than this on average is out of contact, DN (8 bit)",
                                           core::Range{0.0, 255.0});
  if (o.max_shift_px > o.registrar.max_offset_px) {
    throw core::ParameterError(params.node_name() + ": max_shift_px: must not exceed " +
                               std::to_string(o.registrar.max_offset_px) + " px, the largest measurable offset");
  }
  return o;
}

void MosaickerComponent::declare_outputs(const core::Params& params) {
  region_id_ = params.declare("region_id", "region_0", "Region the mosaic starts with (mosaic frame mosaic_<region_id>)");
  if (region_id_.empty()) throw core::ParameterError(params.node_name() + ": region_id: must not be empty");
  image_max_px_ = params.declare("image_max_px", image_max_px_,
                                 "/mosaic/image is downscaled by an integer factor to at most this per side, px",
                                 core::Range{64, 16384});
  image_rate_hz_ = params.declare("image_rate_hz", image_rate_hz_,
                                  "Rate of /mosaic/image and /mosaic/info (only when changed), Hz", core::Range{0.5, 30.0});
  origin_pose_max_age_s_ = params.declare("origin_pose_max_age_s", origin_pose_max_age_s_,
                                          "Largest |stamp difference| between the region's first frame and the "
                                          "/probe/camera_pose taken as its origin, s",
                                          core::Range{0.001, 10.0});
  image_rotation_deg_ = params.declare("image_rotation_deg", image_rotation_deg_,
                                       "R_D^I: the pCLE image's rotation about the probe axis z_D, deg",
                                       core::Range{-180.0, 180.0});
  save_dir_ = params.declare("save_dir", "", "Write each closed region's mosaic (PNG + YAML) here; empty = off");
  stats_period_s_ = params.declare("stats_period_s", stats_period_s_,
                                   "Period of the one-line summary (frames, valid %, cost), s", core::Range{0.1, 3600.0});
  T_tip_image_ = Eigen::Isometry3d(Eigen::AngleAxisd(image_rotation_deg_ * kPi / 180.0, Eigen::Vector3d::UnitZ()));
  camera_gate_um_ = params.declare("camera_gate_um", camera_gate_um_,
                                   "A frame registered farther than this from where the camera's track (with the "
                                   "learnt offset) puts it is placed there instead, um",
                                   core::Range{10.0, 100000.0});
  GapBridgeOptions bridge;
  bridge.offset_frames = params.declare("camera_offset_frames", bridge.offset_frames,
                                        "Registered frames the offset between the mosaic and the camera's track of "
                                        "the tip is averaged over (frames across a gap are placed with it)",
                                        core::Range{1, 100000});
  const double max_lag_ms = params.declare("camera_max_lag_ms", static_cast<double>(bridge.max_extrapolation_ns) * 1e-6,
                                           "The camera's track is not extrapolated further than this past its newest "
                                           "pose (a turn in the path would be missed); beyond it frames go unchecked, ms",
                                           core::Range{10.0, 2000.0});
  bridge.max_extrapolation_ns = static_cast<std::int64_t>(max_lag_ms * 1e6);
  bridge_ = GapBridge(bridge);
}

void MosaickerComponent::on_image(const sensor_msgs::msg::Image& msg) {
  const auto start = std::chrono::steady_clock::now();
  const std::int64_t stamp_ns = core::from_time_msg(msg.header().stamp());
  cv::Mat frame;
  const core::Status converted = image_msg_to_mono8(msg, &mono8_, &frame);
  pose_sub_->deliver_pending();
  record_pose_lag(stamp_ns);
  if (const std::optional<cv::Point2d> expected_px = bridge_.predict(stamp_ns)) {
    mosaicker_.expect_near(*expected_px, camera_gate_um_ / mosaicker_.um_per_px());
    predict_across_gap(*expected_px);  // used if this frame comes after a lost one or a gap in the stamps
  } else if (bridge_.has_origin()) {
    // The camera's poses stopped coming or fell behind (a stalled process): a frame after a gap
    // waits for them rather than registering unchecked, which on sparse structure goes astray.
    mosaicker_.estimate_missing();
    ++period_.unchecked;
  }
  // A bad message still goes through process() (empty frame -> kBadInput), which counts it.
  const MosaicStep step = mosaicker_.process(converted ? frame : cv::Mat(), stamp_ns);
  if (step.status == MosaicStatus::kBadInput) warn_bad_input(converted ? step.message : converted.message());
  publish_shift(step, stamp_ns);
  track_region(step);
  const double cost_ms = elapsed_ms(start);
  period_.cost_ms_sum += cost_ms;
  period_.cost_ms_max = std::max(period_.cost_ms_max, cost_ms);
}

// While out of contact, or over untextured tissue, the probe moves on; the held position then
// puts the next frame where the probe was, possibly more than a field of view away. The
// camera's track of the tip, brought into the mosaic through T_C^I and the offset the
// registered frames taught the bridge, says where to look (and where to place the frame if
// nothing registers): anchored to the whole region, so that neither a false match before the
// gap nor the camera's noise adds up over the gaps of a scan. Gaps the mosaicker's own search
// spans are left to it.
void MosaickerComponent::predict_across_gap(cv::Point2d predicted_px) {
  const cv::Point2d held_px = mosaicker_.position_px();
  if (std::hypot(predicted_px.x - held_px.x, predicted_px.y - held_px.y) < mosaicker_.options().lost_search_px) return;
  mosaicker_.predict_lost_position(predicted_px);
  if (mosaicker_.lost()) ++period_.predicted;  // a stamp gap makes the frame lost too, uncounted
}

// How stale the camera's track is at each frame: the bridge extrapolates over this lag.
void MosaickerComponent::record_pose_lag(std::int64_t stamp_ns) {
  const std::optional<std::int64_t> lag_ns = bridge_.pose_lag_ns(stamp_ns);
  if (!lag_ns) return;
  const double lag_ms = static_cast<double>(*lag_ns) * 1e-6;
  period_.pose_lag_ms_sum += lag_ms;
  period_.pose_lag_ms_max = std::max(period_.pose_lag_ms_max, lag_ms);
  ++period_.lag_frames;
}

void MosaickerComponent::warn_bad_input(const std::string& why) {
  ++period_.bad_input;
  last_bad_reason_ = why;
  if (bad_warned_) return;  // later ones are summed up in the summary line
  bad_warned_ = true;
  node_.log().warn("unusable /pcle/image frame: {}; expected mono8 (or mono16) {}x{}, as pcle_bridge publishes "
                   "the endomicroscope's frames; a MosaicShift with valid = false goes out for each such frame, "
                   "further ones are summed up every {} s",
                   why, mosaicker_.options().frame_width_px, mosaicker_.options().frame_height_px, stats_period_s_);
}

void MosaickerComponent::publish_shift(const MosaicStep& step, std::int64_t stamp_ns) {
  const double um = mosaicker_.um_per_px();
  endoscan_msgs::msg::MosaicShift& m = shift_msg_;
  m.header().stamp(core::to_time_msg(stamp_ns));
  m.header().frame_id(frame_id_);
  m.region_id(region_id_);
  m.frame_sequence(static_cast<std::uint64_t>(step.frame_index));
  m.dx_um(step.valid ? step.dx_px * um : 0.0);
  m.dy_um(step.valid ? step.dy_px * um : 0.0);
  m.x_um(step.x_px * um);
  m.y_um(step.y_px * um);
  m.ncc(step.ncc);
  m.valid(step.valid);
  m.drift_corrected(step.valid && step.drift_corrected);
  shift_pub_->publish(m);
}

void MosaickerComponent::track_region(const MosaicStep& step) {
  ++region_.frames;
  ++period_.frames;
  ++period_.by_status.at(static_cast<std::size_t>(step.status));
  if (!step.valid) return;
  ++region_.valid;
  ++period_.valid;
  region_.newest_stamp_ns = step.stamp_ns;
  const cv::Point2d p(step.x_px, step.y_px);
  region_.min_px = cv::Point2d(std::min(region_.min_px.x, p.x), std::min(region_.min_px.y, p.y));
  region_.max_px = cv::Point2d(std::max(region_.max_px.x, p.x), std::max(region_.max_px.y, p.y));
  changed_ = true;
  if (step.status != MosaicStatus::kPlaced) bridge_.observe(step.stamp_ns, p);
  if (region_.first_valid_stamp_ns < 0) {
    region_.first_valid_stamp_ns = step.stamp_ns;
    take_origin_pose();
  }
}

void MosaickerComponent::on_request(const endoscan_msgs::msg::ScanRequest& msg) {
  const std::string& requested = msg.region_id();
  if (msg.command() == endoscan_msgs::msg::ScanRequest_Constants::COMMAND_NEW_REGION) {
    close_region();
    start_region(requested.empty() ? "region_" + std::to_string(regions_started_) : requested);
    return;
  }
  if (msg.command() != endoscan_msgs::msg::ScanRequest_Constants::COMMAND_START || requested.empty()) return;
  if (executive_moving() && requested != region_id_) {
    node_.log().warn("scan request for region {} ignored: the executive is {} region {}; abort first", requested,
                     executive_state_, region_id_);
    return;
  }
  switch_region(requested);
}

bool MosaickerComponent::executive_moving() const {
  constexpr auto kStatusFresh = std::chrono::seconds(1);  // /scan/status comes at 10 Hz
  const bool moving = executive_state_ == "GLOBAL" || executive_state_ == "LOCAL" || executive_state_ == "RETURNING";
  return moving && std::chrono::steady_clock::now() - executive_state_time_ < kStatusFresh;
}

// Only the states that move the probe toward or over a region: a STOPPED or DONE status
// still names the previous region, and must not reopen it once a new one has started.
void MosaickerComponent::on_status(const endoscan_msgs::msg::ScanStatus& msg) {
  executive_state_ = msg.state();
  executive_state_time_ = std::chrono::steady_clock::now();
  if (msg.region_id().empty() || (msg.state() != "GLOBAL" && msg.state() != "LOCAL")) return;
  if (msg.region_id() == region_id_) return;
  node_.log().warn("region {} learnt from /scan/status ({}): its /scan/request never reached this mosaicker",
                   msg.region_id(), msg.state());
  switch_region(msg.region_id());
}

void MosaickerComponent::switch_region(const std::string& region_id) {
  if (region_id == region_id_) return;
  close_region();
  start_region(region_id);
}

void MosaickerComponent::on_camera_pose(const geometry_msgs::msg::PoseStamped& msg) {
  Eigen::Isometry3d T_camera_tip;
  if (core::Status s = geometry::from_pose_msg(msg.pose(), &T_camera_tip); !s) {
    node_.log().debug("/probe/camera_pose ignored: {}", s.message());
    return;
  }
  bridge_.add_pose(core::from_time_msg(msg.header().stamp()), T_camera_tip);
  // A pose stamped near the region's first frame may arrive after it (marker latency).
  if (region_.first_valid_stamp_ns >= 0 && !origin_pose_) take_origin_pose();
}

void MosaickerComponent::take_origin_pose() {
  const auto max_age_ns = static_cast<std::int64_t>(origin_pose_max_age_s_ * 1e9);
  const std::optional<Eigen::Isometry3d> T_camera_tip = bridge_.pose_near(region_.first_valid_stamp_ns, max_age_ns);
  if (!T_camera_tip) return;
  origin_pose_ = *T_camera_tip * T_tip_image_;
  bridge_.start_region(*origin_pose_, mosaicker_.um_per_px());
  const Eigen::Vector3d t = origin_pose_->translation();
  node_.log().info("region {}: origin pose from /probe/camera_pose near its first frame: "
                   "({:.2f}, {:.2f}, {:.2f}) mm in the camera frame",
                   region_id_, 1e3 * t.x(), 1e3 * t.y(), 1e3 * t.z());
  changed_ = true;
}

void MosaickerComponent::publish_mosaic() {
  if (!changed_) return;
  changed_ = false;
  int factor = 1;
  const cv::Mat& image = mosaicker_.canvas_preview(image_max_px_, &factor);
  fill_info(image, factor);
  if (!image.empty()) {
    image_msg_.header() = info_msg_.header();
    image_msg_.encoding("mono8");
    image_msg_.width(static_cast<std::uint32_t>(image.cols));
    image_msg_.height(static_cast<std::uint32_t>(image.rows));
    image_msg_.step(static_cast<std::uint32_t>(image.cols));
    image_msg_.is_bigendian(0);
    const cv::Mat packed = image.isContinuous() ? image : image.clone();
    image_msg_.data().assign(packed.datastart, packed.dataend);
    image_pub_->publish(image_msg_);
  }
  info_pub_->publish(info_msg_);
}

void MosaickerComponent::fill_info(const cv::Mat& image, int factor) {
  endoscan_msgs::msg::MosaicInfo& m = info_msg_;
  m.header().stamp(core::to_time_msg(region_.newest_stamp_ns));
  m.header().frame_id(frame_id_);
  m.region_id(region_id_);
  m.um_per_pixel(mosaicker_.um_per_px() * factor);
  m.width_px(static_cast<std::uint32_t>(image.cols));
  m.height_px(static_cast<std::uint32_t>(image.rows));
  // Pixel centres: canvas pixel c covers [c - 0.5, c + 0.5], published pixel p covers f canvas pixels.
  const cv::Point2d origin = mosaicker_.canvas_origin_px();
  m.origin_x_px((origin.x + 0.5) / factor - 0.5);
  m.origin_y_px((origin.y + 0.5) / factor - 0.5);
  const cv::Point2d extent = extent_um();
  m.extent_x_um(extent.x);
  m.extent_y_um(extent.y);
  m.frame_count(static_cast<std::uint64_t>(mosaicker_.canvas().frame_count()));
  m.origin_pose_known(origin_pose_.has_value());
  m.origin_pose(origin_pose_ ? geometry::to_pose_msg(*origin_pose_) : geometry_msgs::msg::Pose());
}

cv::Point2d MosaickerComponent::extent_um() const {
  if (region_.valid == 0) return {0.0, 0.0};
  const MosaickerOptions& o = mosaicker_.options();
  const double um = mosaicker_.um_per_px();
  // The frames' bounding box: the centres' range plus one frame.
  return {(region_.max_px.x - region_.min_px.x + o.frame_width_px) * um,
          (region_.max_px.y - region_.min_px.y + o.frame_height_px) * um};
}

void MosaickerComponent::start_region(const std::string& region_id) {
  ++regions_started_;
  region_id_ = region_id;
  frame_id_ = "mosaic_" + region_id;
  mosaicker_.reset();
  region_ = RegionStats();
  origin_pose_.reset();
  bridge_.clear_region();
  changed_ = true;  // the next tick tells viewers the region changed
  node_.log().info("region {} started (mosaic frame {})", region_id_, frame_id_);
}

void MosaickerComponent::close_region() {
  publish_mosaic();  // the region's final state, if the timer has not shown it yet
  if (region_.frames == 0) {
    node_.log().debug("region {} closed without frames", region_id_);
    return;
  }
  const cv::Point2d extent = extent_um();
  const double valid_pct = region_.frames > 0 ? 100.0 * static_cast<double>(region_.valid) / static_cast<double>(region_.frames) : 0.0;
  node_.log().info("region {} closed: {} frames, {:.1f}% valid, {} blended, extent {:.0f} x {:.0f} um", region_id_,
                   region_.frames, valid_pct, mosaicker_.canvas().frame_count(), extent.x, extent.y);
  if (!save_dir_.empty() && mosaicker_.canvas().frame_count() > 0) save_region();
}

void MosaickerComponent::save_region() const {
  const std::filesystem::path dir(save_dir_);
  const std::string stem = "mosaic_" + file_safe(region_id_);
  const std::string png = (dir / (stem + ".png")).string();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const cv::Mat canvas = mosaicker_.canvas_image();
  if (ec || !cv::imwrite(png, canvas)) {
    node_.log().warn("region {}: cannot write {}: is save_dir writable?", region_id_, png);
    return;
  }
  std::ofstream((dir / (stem + ".yaml")).string()) << region_yaml(canvas.size()) << "\n";
  node_.log().info("region {}: mosaic saved as {} (and .yaml)", region_id_, png);
}

std::string MosaickerComponent::region_yaml(cv::Size canvas_px) const {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "region_id" << YAML::Value << region_id_;
  out << YAML::Key << "um_per_pixel" << YAML::Value << mosaicker_.um_per_px();
  out << YAML::Key << "width_px" << YAML::Value << canvas_px.width;
  out << YAML::Key << "height_px" << YAML::Value << canvas_px.height;
  out << YAML::Key << "origin_x_px" << YAML::Value << mosaicker_.canvas_origin_px().x;
  out << YAML::Key << "origin_y_px" << YAML::Value << mosaicker_.canvas_origin_px().y;
  out << YAML::Key << "frame_count" << YAML::Value << mosaicker_.canvas().frame_count();
  out << YAML::Key << "frames_seen" << YAML::Value << region_.frames;
  out << YAML::Key << "origin_pose_known" << YAML::Value << origin_pose_.has_value();
  if (origin_pose_) emit_pose(out, *origin_pose_);
  out << YAML::EndMap;
  return out.c_str();
}

void MosaickerComponent::log_summary() {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(now - last_summary_).count();
  last_summary_ = now;
  const PeriodStats p = period_;
  period_ = PeriodStats();
  if (p.frames == 0) {
    node_.log().debug("no /pcle/image frames in the last {:.1f} s", elapsed_s);
    return;
  }
  const double n = static_cast<double>(p.frames);
  const auto placed = p.by_status.at(static_cast<std::size_t>(MosaicStatus::kPlaced));
  node_.log().info("{} frames in {:.1f} s ({:.1f} Hz), {:.1f}% valid (invalid: {}; {} lost frames given the camera's "
                   "position, {} placed there, {} without a recent camera pose), cost mean {:.2f} ms max {:.2f} ms; "
                   "camera pose lag mean {:.0f} ms max {:.0f} ms; region {}: {} frames blended, at ({:.0f}, {:.0f}) um",
                   p.frames, elapsed_s, elapsed_s > 0.0 ? n / elapsed_s : 0.0, 100.0 * static_cast<double>(p.valid) / n,
                   invalid_reasons(p.by_status), p.predicted, placed, p.unchecked, p.cost_ms_sum / n, p.cost_ms_max,
                   p.lag_frames > 0 ? p.pose_lag_ms_sum / static_cast<double>(p.lag_frames) : 0.0, p.pose_lag_ms_max,
                   region_id_, mosaicker_.canvas().frame_count(),
                   mosaicker_.position_px().x * mosaicker_.um_per_px(), mosaicker_.position_px().y * mosaicker_.um_per_px());
  if (p.bad_input > 0) {
    node_.log().warn("{} unusable /pcle/image frames in the last {:.1f} s (sent as valid = false); newest: {}",
                     p.bad_input, elapsed_s, last_bad_reason_);
  }
}

}  // namespace endoscan::pcle
