#include "viewer_component.hpp"

#include "endoscan/geometry/pose_msgs.hpp"
#include "ros_image.hpp"
#include "surface_msgs.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cmath>
#include <cstring>

namespace endoscan::viewer {
namespace {

using Q = core::QosProfile;
namespace Request = endoscan_msgs::msg::ScanRequest_Constants;
constexpr double kNsPerMs = 1e6;
constexpr double kMinWidthMm = 0.5;
constexpr double kMaxWidthMm = 5.0;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Channel byte, stamp (float64 ms), payload.
std::shared_ptr<const std::string> framed(Channel channel, std::int64_t stamp_ns, const void* data, std::size_t size) {
  auto out = std::make_shared<std::string>(1 + sizeof(double) + size, '\0');
  (*out)[0] = static_cast<char>(channel);
  const double stamp_ms = static_cast<double>(stamp_ns) / kNsPerMs;
  std::memcpy(&(*out)[1], &stamp_ms, sizeof(stamp_ms));
  if (size > 0) std::memcpy(&(*out)[1 + sizeof(double)], data, size);
  return out;
}

/// float32 x, y, z, grey per point, at most `max_points` (every n-th).
std::vector<float> cloud_floats(const stereo::SurfaceCloud& cloud, const sensor_msgs::msg::PointCloud2& msg,
                                std::size_t max_points) {
  int intensity_offset = -1;
  for (const auto& f : msg.fields()) {
    if (f.name() == "intensity" && f.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32) {
      intensity_offset = static_cast<int>(f.offset());
    }
  }
  const std::size_t step = std::max<std::size_t>(1, (cloud.points.size() + max_points - 1) / max_points);
  std::vector<float> out;
  out.reserve(4 * (cloud.points.size() / step + 1));
  for (std::size_t i = 0; i < cloud.points.size(); i += step) {
    const stereo::SurfacePoint& p = cloud.points[i];
    float grey = (static_cast<float>(p.r) + static_cast<float>(p.g) + static_cast<float>(p.b)) / 3.0F;
    if (intensity_offset >= 0) std::memcpy(&grey, msg.data().data() + i * msg.point_step() + intensity_offset, 4);
    out.insert(out.end(), {p.x, p.y, p.z, grey});
  }
  return out;
}

}  // namespace

ViewerComponent::ViewerComponent(core::Node& node, const core::Params& params) : node_(node) {
  const WebServerOptions server_options = declare_server(params);
  overlay_.size_m = 1e-3 * params.declare("overlay_size_mm", 1e3 * overlay_.size_m,
                                          "Side of the pCLE frame drawn on the marker's plane, mm", core::Range{0.5, 50.0});
  overlay_.opacity = params.declare("overlay_opacity", overlay_.opacity, "Of the pCLE frame over the camera image",
                                    core::Range{0.0, 1.0});
  jpeg_quality_ = params.declare("jpeg_quality", jpeg_quality_, "JPEG quality of the images sent to browsers",
                                 core::Range{10, 100});
  const double camera_rate_hz = params.declare("camera_rate_hz", 10.0, "Camera (AR) view to the browsers, Hz",
                                               core::Range{1.0, 30.0});
  mosaic_period_s_ = 1.0 / params.declare("mosaic_rate_hz", 2.0, "Mosaic view to the browsers, Hz", core::Range{0.1, 10.0});
  cloud_period_s_ = 1.0 / params.declare("cloud_rate_hz", 0.5, "Fused cloud and surface to the browsers, Hz",
                                         core::Range{0.05, 5.0});
  max_cloud_points_ = static_cast<std::size_t>(params.declare(
      "max_cloud_points", static_cast<std::int64_t>(max_cloud_points_), "Points per cloud sent to a browser",
      core::Range{1000, 5e6}));
  default_pattern_ = params.declare("pattern", default_pattern_, "A click's scan pattern unless the page says: spiral or raster");
  if (default_pattern_ != "spiral" && default_pattern_ != "raster") {
    throw core::ParameterError(params.node_name() + ": pattern = '" + default_pattern_ + "': expected spiral or raster");
  }
  default_width_mm_ = params.declare("width_mm", default_width_mm_, "A click's scan width unless the page says, mm",
                                     core::Range{kMinWidthMm, kMaxWidthMm});
  const double stats_period_s = params.declare("stats_period_s", 10.0, "One-line summary this often, s",
                                               core::Range{1.0, 3600.0});
  ar_left_pub_ = node.create_publisher<sensor_msgs::msg::Image>("/ar/left/image_raw", Q::sensor_data());
  ar_right_pub_ = node.create_publisher<sensor_msgs::msg::Image>("/ar/right/image_raw", Q::sensor_data());
  request_pub_ = node.create_publisher<endoscan_msgs::msg::ScanRequest>("/scan/request", Q::default_profile());
  subscribe();
  server_options_ = server_options;
  send_timer_ = node.create_timer(1.0 / camera_rate_hz, [this] { send_views(); });
  stats_timer_ = node.create_timer(stats_period_s, [this] { log_summary(); });
}

ViewerComponent::~ViewerComponent() { server_.stop(); }

// On the first tick, not in the constructor: `endoscan run viewer --list-params` builds the
// component without starting it and must not take the port from a running viewer.
void ViewerComponent::start_server() {
  server_started_ = true;
  // Without the page the rest still runs (the AR topics): a second system on this machine,
  // or a test beside a running one, must not stop for want of the port.
  if (core::Status s = server_.start(server_options_, [this](const std::string& text) { on_browser(text); }); !s) {
    node_.log().error("{}; the AR topics run, the page does not (set the viewer's port or address)", s.message());
  } else {
    node_.log().info("viewer at http://{}:{}/ (serving {})", server_options_.address, server_.port(),
                     server_options_.root_dir);
  }
}

WebServerOptions ViewerComponent::declare_server(const core::Params& params) {
  WebServerOptions o;
  o.address = params.declare("address", o.address, "Address the page is served at (0.0.0.0: the LAN)");
  o.port = params.declare("port", o.port, "TCP port of the page (0: any free one)", core::Range{0, 65535});
  const std::string web = std::string(ENDOSCAN_SOURCE_DIR) + "/web";
  o.root_dir = params.declare("web_dir", web + "/viewer", "Folder of the page (index.html, viewer.js)");
  const std::string three = params.declare("three_dir", web + "/node_modules/three",
                                           "three.js from npm (tools/setup.sh installs it)");
  o.mapped_dirs = {{"/three/", three + "/"}};
  o.acknowledged_channels = {"camera", "mosaic"};  // the page acks each image once painted
  return o;
}

void ViewerComponent::subscribe() {
  core::Node& n = node_;
  auto keep = [this](auto s) { subscriptions_.push_back(s); };
  keep(n.create_subscription<sensor_msgs::msg::Image>(
      "/stereo/left/image_raw", Q::sensor_data(), [this](const sensor_msgs::msg::Image& m) { on_camera(m, &left_); }));
  keep(n.create_subscription<sensor_msgs::msg::Image>(
      "/stereo/right/image_raw", Q::sensor_data(), [this](const sensor_msgs::msg::Image& m) { on_camera(m, &right_); }));
  keep(n.create_subscription<sensor_msgs::msg::CameraInfo>(
      "/stereo/left/camera_info", Q::latched(), [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m, &left_); }));
  keep(n.create_subscription<sensor_msgs::msg::CameraInfo>(
      "/stereo/right/camera_info", Q::latched(),
      [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m, &right_); }));
  keep(n.create_subscription<geometry_msgs::msg::PoseStamped>(
      "/probe/marker_pose", Q::sensor_data(), [this](const geometry_msgs::msg::PoseStamped& m) { on_marker(m); }));
  keep(n.create_subscription<sensor_msgs::msg::Image>("/pcle/image", Q::sensor_data(),
                                                      [this](const sensor_msgs::msg::Image& m) { on_pcle(m); }));
  keep(n.create_subscription<sensor_msgs::msg::Image>("/mosaic/image", Q::sensor_data(),
                                                      [this](const sensor_msgs::msg::Image& m) { on_mosaic(m); }));
  keep(n.create_subscription<sensor_msgs::msg::PointCloud2>(
      "/fusion/cloud", Q::latched(), [this](const sensor_msgs::msg::PointCloud2& m) { on_cloud(m, Channel::kFusion); }));
  keep(n.create_subscription<sensor_msgs::msg::PointCloud2>(
      "/surface/points", Q::latched(), [this](const sensor_msgs::msg::PointCloud2& m) { on_cloud(m, Channel::kSurface); }));
  keep(n.create_subscription<endoscan_msgs::msg::ScanStatus>(
      "/scan/status", Q::default_profile(), [this](const endoscan_msgs::msg::ScanStatus& m) { on_status(m); }));
}

// Nobody looking (no browser, no AR subscriber): the images are not even converted, so the
// viewer costs the rest of the system next to nothing.
bool ViewerComponent::watched() const {
  return server_.browsers() > 0 || ar_left_pub_->matched_count() > 0 || ar_right_pub_->matched_count() > 0;
}

void ViewerComponent::on_camera(const sensor_msgs::msg::Image& msg, CameraView* view) {
  if (!watched()) return;
  cv::Mat image;
  if (!stereo::from_image_msg(msg, &image) || image.type() != CV_8UC3) return;
  std::lock_guard<std::mutex> lock(mutex_);
  view->image = image;
  view->stamp_ns = core::from_time_msg(msg.header().stamp());
}

// The rectified projection P = K [I | t]: K its left 3x3, t = P's 4th column over the focal
// lengths (the right camera's baseline).
void ViewerComponent::on_camera_info(const sensor_msgs::msg::CameraInfo& msg, CameraView* view) {
  const auto& p = msg.p();
  if (!(p[0] > 0.0) || !(p[5] > 0.0)) return;
  Eigen::Matrix3d K;
  K << p[0], p[1], p[2], p[4], p[5], p[6], p[8], p[9], p[10];
  std::lock_guard<std::mutex> lock(mutex_);
  view->K = K;
  view->offset_m = Eigen::Vector3d(p[3] / p[0], p[7] / p[5], p[11]);
}

void ViewerComponent::on_marker(const geometry_msgs::msg::PoseStamped& msg) {
  Eigen::Isometry3d T;
  if (!geometry::from_pose_msg(msg.pose(), &T)) return;
  std::lock_guard<std::mutex> lock(mutex_);
  T_camera_marker_ = T;
  marker_stamp_ns_ = core::from_time_msg(msg.header().stamp());
}

void ViewerComponent::on_pcle(const sensor_msgs::msg::Image& msg) {
  if (!watched()) return;
  cv::Mat frame;
  if (!stereo::from_image_msg(msg, &frame) || frame.type() != CV_8UC1) return;
  std::lock_guard<std::mutex> lock(mutex_);
  pcle_ = frame;
  pcle_stamp_ns_ = now_ns();  // the wall clock at arrival: the browser measures its paint delay from it
}

void ViewerComponent::on_mosaic(const sensor_msgs::msg::Image& msg) {
  if (!watched()) return;
  cv::Mat mosaic;
  if (!stereo::from_image_msg(msg, &mosaic) || mosaic.type() != CV_8UC1) return;
  std::lock_guard<std::mutex> lock(mutex_);
  mosaic_ = mosaic;
  mosaic_stamp_ns_ = core::from_time_msg(msg.header().stamp());
  mosaic_changed_ = true;
}

void ViewerComponent::on_cloud(const sensor_msgs::msg::PointCloud2& msg, Channel channel) {
  stereo::SurfaceCloud cloud;
  if (core::Status s = stereo::from_point_cloud2(msg, &cloud); !s) {
    node_.log().warn("a cloud for the browsers is not usable: {}", s.message());
    return;
  }
  const std::vector<float> floats = cloud_floats(cloud, msg, max_cloud_points_);
  auto payload = framed(channel, core::from_time_msg(msg.header().stamp()), floats.data(), floats.size() * sizeof(float));
  std::lock_guard<std::mutex> lock(mutex_);
  pending_cloud_[channel == Channel::kFusion ? 0 : 1] = payload;
  if (channel == Channel::kSurface) surface_dirty_ = true;
}

void ViewerComponent::on_status(const endoscan_msgs::msg::ScanStatus& msg) {
  const nlohmann::json status = {{"type", "status"},
                                 {"state", msg.state()},
                                 {"region_id", msg.region_id()},
                                 {"waypoint_index", msg.waypoint_index()},
                                 {"waypoint_count", msg.waypoint_count()},
                                 {"progress", msg.progress_fraction()},
                                 {"coverage", msg.coverage_fraction()},
                                 {"in_contact", msg.in_contact()},
                                 {"message", msg.message()}};
  server_.broadcast("status", std::make_shared<const std::string>(status.dump()), false);
}

// On the server's thread: parse, check, publish (a DataWriter may be written from any thread).
void ViewerComponent::on_browser(const std::string& text) {
  endoscan_msgs::msg::ScanRequest request;
  if (core::Status s = pick_request(text, &request); !s) {
    ++bad_messages_;
    node_.log().warn("browser message ignored: {}", s.message());
    notice(s.message());
    return;
  }
  request_pub_->publish(request);
  ++picks_;
  node_.log().info("scan request from the viewer: region {} at pixel ({:.0f}, {:.0f}), {} {} mm", request.region_id(),
                   request.target_u_px(), request.target_v_px(),
                   request.pattern() == Request::PATTERN_RASTER ? "raster" : "spiral", request.width_mm());
  notice("scan of region " + request.region_id() + " requested");
}

core::Status ViewerComponent::pick_request(const std::string& text, endoscan_msgs::msg::ScanRequest* request) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return core::Status::error("not a JSON object");
  if (j.value("type", "") != "pick") return core::Status::error("unknown message type '" + j.value("type", "") + "'");
  if (!j.contains("u") || !j.contains("v") || !j["u"].is_number() || !j["v"].is_number()) {
    return core::Status::error("a pick needs numbers u and v (left-image pixels)");
  }
  const double u = j["u"].get<double>();
  const double v = j["v"].get<double>();
  const std::string pattern = j.value("pattern", default_pattern_);
  const double width_mm = j.contains("width_mm") && j["width_mm"].is_number() ? j["width_mm"].get<double>() : default_width_mm_;
  cv::Size size;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    size = left_.image.size();
  }
  if (!std::isfinite(u) || !std::isfinite(v) || u < 0.0 || v < 0.0 || (size.width > 0 && (u >= size.width || v >= size.height))) {
    return core::Status::error("pick at (" + std::to_string(u) + ", " + std::to_string(v) + ") is outside the left image");
  }
  if (pattern != "spiral" && pattern != "raster") return core::Status::error("pattern '" + pattern + "': spiral or raster");
  if (!std::isfinite(width_mm) || width_mm < kMinWidthMm || width_mm > kMaxWidthMm) {
    return core::Status::error("width_mm " + std::to_string(width_mm) + " is outside [0.5, 5]");
  }
  request->header().stamp(core::to_time_msg(now_ns()));
  request->region_id(j.contains("region_id") && j["region_id"].is_string() ? j["region_id"].get<std::string>()
                                                                            : "view" + std::to_string(picks_ + 1));
  request->command(Request::COMMAND_START);
  request->target_mode(Request::TARGET_PIXEL);
  request->target_u_px(u);
  request->target_v_px(v);
  request->pattern(pattern == "raster" ? Request::PATTERN_RASTER : Request::PATTERN_SPIRAL);
  request->width_mm(width_mm);
  return core::Status::ok();
}

void ViewerComponent::notice(const std::string& text) {
  const nlohmann::json j = {{"type", "notice"}, {"message", text}};
  server_.broadcast("notice", std::make_shared<const std::string>(j.dump()), false);
}

// The camera image with the pCLE frame on the marker's plane, when both are known.
cv::Mat ViewerComponent::overlaid(const CameraView& view) const {
  cv::Mat image = view.image.clone();
  if (!view.K || !T_camera_marker_ || pcle_.empty()) return image;
  Eigen::Isometry3d T = *T_camera_marker_;
  if (view.offset_m) T.pretranslate(*view.offset_m);
  (void)overlay_on_plane(pcle_, *view.K, T, overlay_, &image);  // a marker behind the camera: the image alone
  return image;
}

void ViewerComponent::publish_ar(const CameraView& view, core::Publisher<sensor_msgs::msg::Image>& pub) {
  if (view.image.empty() || pub.matched_count() == 0) return;
  sensor_msgs::msg::Image msg;
  if (stereo::to_image_msg(overlaid(view), view.stamp_ns, "camera", &msg)) pub.publish(msg);
}

void ViewerComponent::send_jpeg(Channel channel, const cv::Mat& image, std::int64_t stamp_ns) {
  std::vector<std::uint8_t> jpeg;
  if (!cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality_})) return;
  server_.broadcast(channel == Channel::kCamera ? "camera" : "mosaic", framed(channel, stamp_ns, jpeg.data(), jpeg.size()),
                    true);
}

void ViewerComponent::send_views() {
  if (!server_started_) start_server();
  std::lock_guard<std::mutex> lock(mutex_);
  publish_ar(left_, *ar_left_pub_);
  publish_ar(right_, *ar_right_pub_);
  if (server_.browsers() == 0) return;
  const std::int64_t now = now_ns();
  if (!left_.image.empty()) send_jpeg(Channel::kCamera, overlaid(left_), pcle_stamp_ns_ > 0 ? pcle_stamp_ns_ : left_.stamp_ns);
  if (mosaic_changed_ && static_cast<double>(now - last_mosaic_sent_ns_) >= mosaic_period_s_ * 1e9) {
    send_jpeg(Channel::kMosaic, mosaic_, mosaic_stamp_ns_);
    mosaic_changed_ = false;
    last_mosaic_sent_ns_ = now;
  }
  // The fused cloud when it changed; the surface when it changed or a browser joined.
  const std::uint64_t joined = server_.stats().browsers_connected;
  if (joined != browsers_seen_) surface_dirty_ = true;
  browsers_seen_ = joined;
  if (pending_cloud_[0] && static_cast<double>(now - last_cloud_sent_ns_) >= cloud_period_s_ * 1e9) {
    server_.broadcast("fusion", pending_cloud_[0], true);
    pending_cloud_[0].reset();
    last_cloud_sent_ns_ = now;
  }
  if (pending_cloud_[1] && surface_dirty_) {
    server_.broadcast("surface", pending_cloud_[1], true);
    surface_dirty_ = false;
  }
}

void ViewerComponent::log_summary() {
  const WebServerStats s = server_.stats();
  if (s.http_requests == 0 && s.browsers_connected == 0) return;
  node_.log().info("{} browsers now ({} connected since start), {} messages sent, {} replaced unsent (slow browsers), "
                   "{} received ({} picks, {} refused), {} sessions ended on an error",
                   server_.browsers(), s.browsers_connected, s.messages_sent, s.messages_replaced, s.messages_received,
                   picks_.load(), bad_messages_.load(), s.sessions_failed);
}

}  // namespace endoscan::viewer
