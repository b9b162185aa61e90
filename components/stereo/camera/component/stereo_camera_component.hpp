#pragma once
/// @file stereo_camera_component.hpp
/// The stereo laparoscope driver as a component: real cameras in, the simulator's topics out.

#include "endoscan/core/component.hpp"
#include "endoscan/stereo/reconnecting_source.hpp"

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <chrono>
#include <string>
#include <thread>

namespace endoscan::stereo {

/// Publishes what `sim` publishes for its laparoscope, from real hardware or a recording:
/// /stereo/{left,right}/image_raw (bgr8, sensor data QoS, frames "camera" and "camera_right",
/// both images of a pair with the same stamp from the node's clock at grab time) and
/// /stereo/{left,right}/camera_info (latched), from `calibration_file` or, without one, with
/// the image size only. A capture thread grabs pairs at `rate_hz` from a ReconnectingSource,
/// so a camera that is missing or unplugged is retried every `retry_period_s` with a warning
/// per attempt; the component never exits because of the camera.
class StereoCameraComponent : public core::Component {
 public:
  StereoCameraComponent(core::Node& node, const core::Params& params);
  ~StereoCameraComponent() override;
  StereoCameraComponent(const StereoCameraComponent&) = delete;
  StereoCameraComponent& operator=(const StereoCameraComponent&) = delete;

 private:
  struct Publishers;
  struct Calibration;
  StereoSourceOptions declare_source(const core::Params& params) const;
  void declare_output(const core::Params& params);
  void create_publishers();
  void create_source(StereoSourceOptions options);
  void load_calibration(const std::string& path);
  void run();
  void handle_failure(const core::Status& status);
  void publish(const StereoPair& pair);
  void publish_camera_info(const StereoPair& pair);
  bool sleep_until(std::chrono::steady_clock::time_point deadline);

  core::Node& node_;
  double rate_hz_ = 25.0;
  double retry_period_s_ = 1.0;
  std::string left_frame_id_;
  std::string right_frame_id_;
  std::unique_ptr<Publishers> pub_;
  std::unique_ptr<Calibration> calibration_;
  std::unique_ptr<ReconnectingSource> source_;
  cv::Size info_size_px_;  ///< size camera_info was last published for
  bool pair_rejected_ = false;
  bool end_logged_ = false;
  std::mutex stop_mutex_;
  std::condition_variable stop_wake_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

}  // namespace endoscan::stereo
