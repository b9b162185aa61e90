#include "depth_servo_shell.hpp"

#include "endoscan/core/node.hpp"
#include "endoscan/scan/checks.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdlib>
#include <iterator>

namespace endoscan::scan {
namespace {

constexpr double kNsPerS = 1e9;
constexpr double kDefaultDtS = 1.0 / 80.0;
constexpr std::int64_t kMeasuredKeptNs = 1'000'000'000;   // frames arrive well within a second
constexpr std::int64_t kMeasuredNearNs = 50'000'000;      // nearer than this: interpolate

}  // namespace

DepthServoShell::DepthServoShell(const core::Params& params) {
  DepthServoOptions o;
  enabled_ = params.declare("depth_servo", enabled_,
                            "In LOCAL, servo the depth along the probe axis from the pCLE images instead of the camera");
  o.target_indentation_um = params.declare("depth_target_indentation_um", o.target_indentation_um,
                                           "Depth dither peak to peak: the deep phase's indentation past first "
                                           "contact, um",
                                           core::Range{4.0, 45.0});
  o.approach_speed_mm_s = params.declare("depth_approach_speed_mm_s", o.approach_speed_mm_s,
                                         "Advance speed while the pCLE frames are dark, mm/s", core::Range{0.01, 5.0});
  o.max_search_mm = params.declare("depth_max_search_mm", o.max_search_mm,
                                   "Advance without contact after which the depth servo gives up, mm",
                                   core::Range{0.05, 20.0});
  o.depth_noise_um = params.declare("depth_noise_um", o.depth_noise_um,
                                    "Depth jitter of the tip the depth servo cannot see, um", core::Range{0.0, 50.0});
  o.arm_time_constant_s = params.declare("depth_arm_time_constant_s", o.arm_time_constant_s,
                                         "The arm's servo lag the depth servo predicts through, s",
                                         core::Range{0.0, 1.0});
  o.frame_delay_frames = params.declare("depth_frame_delay_frames", o.frame_delay_frames,
                                        "pCLE frames reach the depth servo this many frames late", core::Range{0, 10});
  o.dither_hold_frames = params.declare("depth_dither_hold_frames", o.dither_hold_frames,
                                        "pCLE frames each dither phase is held (more: robust to arm lag)",
                                        core::Range{1, 8});
  o.measured_gain = params.declare("depth_measured_gain", o.measured_gain,
                                   "Per frame, how much of the arm's measured insertion against the predicted "
                                   "depth corrects the prediction (0: prediction alone)",
                                   core::Range{0.0, 1.0});
  o.jump_contrast_ratio = params.declare("depth_jump_contrast_ratio", o.jump_contrast_ratio,
                                         "A bright frame whose contrast falls below this fraction of the running "
                                         "contrast, twice in a row, backs off at once",
                                         core::Range{0.3, 0.98});
  quality_options_.dark_offset_dn = params.declare("depth_dark_offset_dn", quality_options_.dark_offset_dn,
                                                   "pCLE black level, DN", core::Range{0.0, 100.0});
  quality_options_.texture_scale_px =
      params.declare("depth_texture_scale_px", quality_options_.texture_scale_px,
                     "The pCLE texture's contrast is taken against its local level at this Gaussian scale, px "
                     "(structure as large as the view, such as ink lines or holes, is left out)",
                     core::Range{4.0, 50.0});
  if (core::Status s = servo_.configure(o); !s) {
    throw core::ParameterError(params.node_name() + ": depth_*: " + s.message());
  }
}

void DepthServoShell::reset() {
  servo_.reset();
  last_ = DepthCommand{};
  pending_mm_ = 0.0;
  last_stamp_ns_ = -1;
  measured_.clear();
}

void DepthServoShell::add_measured_offset(std::int64_t stamp_ns, double offset_mm) {
  if (!measured_.empty() && stamp_ns <= measured_.back().first) return;
  measured_.emplace_back(stamp_ns, offset_mm);
  while (measured_.front().first < stamp_ns - kMeasuredKeptNs) measured_.pop_front();
}

// Linear between the two measurements around the frame; the nearest one within
// kMeasuredNearNs past either end (the newest measured_cp may be older than the frame).
std::optional<double> DepthServoShell::measured_at(std::int64_t stamp_ns) const {
  if (measured_.empty()) return std::nullopt;
  const auto after = std::lower_bound(measured_.begin(), measured_.end(), stamp_ns,
                                      [](const auto& m, std::int64_t t) { return m.first < t; });
  if (after == measured_.begin() || after == measured_.end()) {
    const auto& nearest = after == measured_.end() ? measured_.back() : measured_.front();
    if (std::abs(nearest.first - stamp_ns) > kMeasuredNearNs) return std::nullopt;
    return nearest.second;
  }
  const auto before = std::prev(after);
  const double f = static_cast<double>(stamp_ns - before->first) / static_cast<double>(after->first - before->first);
  return before->second + f * (after->second - before->second);
}

void DepthServoShell::on_image(const sensor_msgs::msg::Image& msg) {
  const auto rows = static_cast<int>(msg.height());
  const auto cols = static_cast<int>(msg.width());
  if (msg.encoding() != "mono8" || msg.data().size() < static_cast<std::size_t>(rows) * msg.step() || rows == 0) {
    ++skipped_;
    return;
  }
  // A view of the message's pixels: the frame is measured before the callback returns.
  const cv::Mat frame(rows, cols, CV_8UC1, const_cast<std::uint8_t*>(msg.data().data()), msg.step());
  FrameQuality quality;
  if (!measure_frame_quality(frame, quality_options_, &quality)) {
    ++skipped_;
    return;
  }
  // The servo reasons on the depth each frame was taken at, from its capture stamp.
  const std::int64_t stamp_ns = std::max(core::from_time_msg(msg.header().stamp()), last_stamp_ns_);
  const double dt_s = last_stamp_ns_ < 0 || stamp_ns == last_stamp_ns_
                          ? kDefaultDtS
                          : std::min(1.0, static_cast<double>(stamp_ns - last_stamp_ns_) / kNsPerS);
  last_stamp_ns_ = stamp_ns;
  DepthCommand command;
  const double stamp_s = static_cast<double>(stamp_ns) / kNsPerS;
  const std::optional<double> measured_mm = measured_at(stamp_ns);
  const core::Status s = measured_mm ? servo_.update(quality, dt_s, stamp_s, *measured_mm, &command)
                                     : servo_.update(quality, dt_s, stamp_s, &command);
  if (!s) {
    ++skipped_;
    return;
  }
  last_ = command;
  pending_mm_ += command.increment_mm;
  ++frames_;
  if (measured_mm) ++measured_frames_;
}

double DepthServoShell::take_increment_m() {
  const double increment_m = pending_mm_ * 1e-3;
  pending_mm_ = 0.0;
  return increment_m;
}

std::string DepthServoShell::state_text() const {
  return std::string(to_string(last_.state)) + " (offset " + detail::fixed(last_.offset_mm) + " mm, gap " +
         detail::fixed(last_.gap_um, 0) + " um)";
}

std::string DepthServoShell::summary() const {
  return std::to_string(frames_) + " pCLE frames (" + std::to_string(measured_frames_) + " with the arm's measured depth), " +
         std::to_string(skipped_) + " skipped, " + state_text();
}

}  // namespace endoscan::scan
