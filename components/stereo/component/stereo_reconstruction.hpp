#pragma once
/// @file stereo_reconstruction.hpp
/// The `stereo_reconstruction` component.

#include "endoscan/core/component.hpp"
#include "endoscan/stereo/stereo_reconstructor.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace endoscan::stereo {

/// Builds the tissue surface from the stereo laparoscope when asked: on a ScanRequest with
/// COMMAND_RECONSTRUCT on /scan/request, a std_msgs/Empty on /surface/trigger, or once at
/// start (`reconstruct_on_start`). It then subscribes to the two image_raw topics (lazily:
/// images cost bandwidth and nobody needs them between requests), takes the first pair
/// whose stamps agree, runs StereoReconstructor and publishes /surface/points latched
/// (reliable, transient local) in the left camera frame, optionally writing a PLY file.
/// Rectification comes from `calibration_file`, or from the latched camera_info of both
/// cameras when that is empty (as stereo_image_proc does). A request waits until a pair
/// arrives, warning every `request_timeout_s` with what to check: a surface asked for at
/// start-up is not lost to a camera that starts slowly.
class StereoReconstruction : public core::Component {
 public:
  StereoReconstruction(core::Node& node, const core::Params& params);
  ~StereoReconstruction() override;
  StereoReconstruction(const StereoReconstruction&) = delete;
  StereoReconstruction& operator=(const StereoReconstruction&) = delete;

 private:
  struct Images;
  void declare_options(const core::Params& params);
  void request(const char* why);
  void on_camera_info(const sensor_msgs::msg::CameraInfo& msg, bool left);
  void on_image(const sensor_msgs::msg::Image& msg, bool left);
  void check_timeout();
  core::Status ensure_reconstructor();
  void reconstruct(const cv::Mat& left, const cv::Mat& right, std::int64_t stamp_ns);
  void finish_request();

  core::Node& node_;
  ReconstructionOptions options_;
  std::string calibration_file_;
  std::string ply_path_;
  std::string frame_id_;
  double request_timeout_s_ = 5.0;
  StereoReconstructor reconstructor_;
  std::optional<StereoCalibration> calibration_;
  std::optional<CameraCalibration> left_info_, right_info_;
  std::unique_ptr<Images> images_;
  std::int64_t request_started_ns_ = -1;  ///< -1: no request pending
  int warnings_ = 0;                      ///< "still waiting" warnings of this request
  std::shared_ptr<core::Publisher<sensor_msgs::msg::PointCloud2>> cloud_pub_;
  std::shared_ptr<core::Subscription<endoscan_msgs::msg::ScanRequest>> request_sub_;
  std::shared_ptr<core::Subscription<std_msgs::msg::Empty>> trigger_sub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::CameraInfo>> left_info_sub_, right_info_sub_;
  std::shared_ptr<core::Subscription<sensor_msgs::msg::Image>> left_sub_, right_sub_;
  std::shared_ptr<core::Timer> timeout_timer_;
};

}  // namespace endoscan::stereo
