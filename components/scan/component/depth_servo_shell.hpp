#pragma once
/// @file depth_servo_shell.hpp
/// The visual servo's depth channel: /pcle/image frames -> DepthServo increments along z_D.

#include "endoscan/core/params.hpp"
#include "endoscan/scan/depth_servo.hpp"
#include "endoscan/scan/frame_quality.hpp"

#include <endoscan/msgs.hpp>

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <string>

namespace endoscan::scan {

/// Declares the depth servo's parameters (prefix depth_) and runs DepthServo on each pCLE
/// frame the visual servo passes it, adding the increments up until the control step takes
/// them: the pCLE runs at 80 Hz, the control loop at its own rate, and no increment may be
/// lost or applied twice. Frames that are not mono8 (or wrongly sized) are counted and skipped.
/// The arm's measured insertion (add_measured_offset(), from /PSM1/measured_cp) is
/// interpolated to each frame's capture stamp and corrects the servo's prediction of the depth
/// the frame was taken at; without a measurement within 50 ms of the frame it predicts alone.
class DepthServoShell {
 public:
  explicit DepthServoShell(const core::Params& params);

  bool enabled() const { return enabled_; }
  /// A new local scan: searching from where the tip is.
  void reset();
  void on_image(const sensor_msgs::msg::Image& msg);
  /// The tip's kinematic insertion along +z_D since reset(), mm, measured at stamp_ns.
  void add_measured_offset(std::int64_t stamp_ns, double offset_mm);
  /// The increments since the last call, metres along +z_D (deeper = positive).
  double take_increment_m();
  /// "in_contact (offset 0.31 mm, gap 0 um)".
  std::string state_text() const;
  std::string summary() const;
  DepthState state() const { return servo_.state(); }

 private:
  bool enabled_ = true;
  DepthServo servo_;
  FrameQualityOptions quality_options_;
  DepthCommand last_;
  double pending_mm_ = 0.0;
  std::int64_t last_stamp_ns_ = -1;
  std::deque<std::pair<std::int64_t, double>> measured_;  ///< (stamp ns, insertion mm), oldest first
  std::optional<double> measured_at(std::int64_t stamp_ns) const;
  std::uint64_t frames_ = 0;
  std::uint64_t measured_frames_ = 0;
  std::uint64_t skipped_ = 0;
};

}  // namespace endoscan::scan
