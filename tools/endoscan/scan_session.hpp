#pragma once
/// @file scan_session.hpp
/// One region's scan from the command line: the ScanRequest to the scan executive, its
/// /scan/status followed to the end, and what `--out` and the evaluations record meanwhile.

#include "scan_report.hpp"

#include "endoscan/core/node.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace endoscan::cli {

/// What to scan and how long to wait (the `endoscan scan` options).
struct ScanArgs {
  bool record = false;  ///< record trajectories, tips and mosaic shifts (--out, evaluations)
  std::vector<double> target_px;
  std::vector<double> target_m;
  std::string pattern = "spiral";
  double width_mm = 0.0;
  double speed_mm_s = 0.0;
  std::string region_id;
  std::string out_dir;
  double timeout_s = 600.0;
  double ready_timeout_s = 180.0;
};

/// The DDS side of one scan: a participant of its own on ROS_DOMAIN_ID, the request, the
/// status, and (with ScanArgs::record) the planned and timed paths, /probe/pose, the sim's
/// truth and /mosaic/shift while the region is being scanned. Callbacks run on the node's
/// executor; everything they touch is behind one mutex.
class ScanSession {
 public:
  explicit ScanSession(const ScanArgs& args);
  ~ScanSession();
  ScanSession(const ScanSession&) = delete;
  ScanSession& operator=(const ScanSession&) = delete;

  core::Status open();
  core::Status send_request();
  /// Follows the status until DONE, STOPPED or FAULT of this region; 0, 1 (stopped) or 2.
  int follow();
  ScanRecord record();

 private:
  void subscribe();
  void wait_for_subscribers_to_settle() const;
  void on_status(const endoscan_msgs::msg::ScanStatus& msg);
  void on_servo_path(const nav_msgs::msg::Path& msg);
  void print_progress(const endoscan_msgs::msg::ScanStatus& s, bool force);

  ScanArgs args_;
  std::unique_ptr<core::Context> context_;
  std::unique_ptr<core::Node> node_;
  std::shared_ptr<core::Publisher<endoscan_msgs::msg::ScanRequest>> request_pub_;
  std::vector<std::shared_ptr<core::SubscriptionBase>> subscriptions_;
  std::mutex mutex_;
  ScanRecord record_;
  bool started_ = false;  ///< a status of our region in a moving state has been seen
  std::optional<endoscan_msgs::msg::ScanStatus> finished_;
  std::string last_state_;
  std::string last_message_;
  bool ready_ = false;
  std::chrono::steady_clock::time_point last_print_;
  const bool tty_ = isatty(fileno(stderr)) != 0;
};


}  // namespace endoscan::cli
