// A scan on the simulated twin, recorded live by `endoscan record` beside the one-box launch,
// then played by `endoscan play` into a fresh mosaicker: the replayed mosaic must be the live
// one. This is what a user does to re-run the mosaic-PC components on a recorded session.
#include "child_process.hpp"
#include "launch_file.hpp"

#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <mutex>

namespace {

using endoscan::test::ChildProcess;

// What the mosaicker needs to rebuild a region: its frames, the camera's probe poses, and the
// executive's requests and states that name the region.
const std::vector<std::string> kMosaickerInputs = {"/pcle/image", "/probe/camera_pose", "/scan/request",
                                                   "/scan/status"};

std::string mosaicker_params() { return std::string(ENDOSCAN_SOURCE_DIR) + "/config/pcle/mosaicker.yaml"; }

struct SavedMosaic {
  cv::Mat image;
  YAML::Node info;
};

SavedMosaic load_mosaic(const std::string& dir, const std::string& region) {
  SavedMosaic mosaic;
  mosaic.image = cv::imread(dir + "/mosaic_" + region + ".png", cv::IMREAD_GRAYSCALE);
  if (std::filesystem::exists(dir + "/mosaic_" + region + ".yaml")) {
    mosaic.info = YAML::LoadFile(dir + "/mosaic_" + region + ".yaml");
  }
  return mosaic;
}

/// Every /mosaic/shift of valid frames, by frame sequence: where the mosaicker placed each frame.
class ShiftLog {
 public:
  ShiftLog(int domain_id, const std::string& name) {
    endoscan::core::ContextOptions options;
    options.domain_id = domain_id;
    options.participant_name = name;
    options.transport.localhost_only = true;
    if (!endoscan::core::Context::create(options, &context_).is_ok()) return;
    node_ = std::make_unique<endoscan::core::Node>(*context_, name, endoscan::core::Params());
    subscription_ = node_->create_subscription<endoscan_msgs::msg::MosaicShift>(
        "/mosaic/shift", endoscan::core::QosProfile::default_profile().with_depth(200),
        [this](const endoscan_msgs::msg::MosaicShift& m) {
          if (!m.valid() || m.region_id() != "replayed") return;
          std::lock_guard<std::mutex> lock(mutex_);
          positions_um_[m.frame_sequence()] = cv::Point2d(m.x_um(), m.y_um());
        });
    node_->start();
  }
  ~ShiftLog() {
    if (node_) node_->stop();
  }
  std::map<std::uint64_t, cv::Point2d> positions_um() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return positions_um_;
  }

 private:
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
  std::shared_ptr<endoscan::core::Subscription<endoscan_msgs::msg::MosaicShift>> subscription_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, cv::Point2d> positions_um_;
};

/// Distances between the live and the replayed position of each frame both placed, sorted.
std::vector<double> position_differences_um(const std::map<std::uint64_t, cv::Point2d>& live,
                                            const std::map<std::uint64_t, cv::Point2d>& replay) {
  std::vector<double> differences;
  for (const auto& [sequence, position] : live) {
    const auto other = replay.find(sequence);
    if (other != replay.end()) differences.push_back(cv::norm(position - other->second));
  }
  std::sort(differences.begin(), differences.end());
  return differences;
}

/// Mean |difference| over the pixels both mosaics cover, the two aligned on their first
/// frame's centre (the origin each YAML gives).
double aligned_mean_difference_dn(const SavedMosaic& a, const SavedMosaic& b) {
  const cv::Point2i shift(static_cast<int>(std::lround(b.info["origin_x_px"].as<double>() - a.info["origin_x_px"].as<double>())),
                          static_cast<int>(std::lround(b.info["origin_y_px"].as<double>() - a.info["origin_y_px"].as<double>())));
  const cv::Rect in_a = cv::Rect(0, 0, a.image.cols, a.image.rows) & cv::Rect(-shift.x, -shift.y, b.image.cols, b.image.rows);
  const cv::Mat crop_a = a.image(in_a);
  const cv::Mat crop_b = b.image(in_a + shift);
  cv::Mat difference;
  cv::absdiff(crop_a, crop_b, difference);
  const cv::Mat both = (crop_a > 0) & (crop_b > 0);
  return cv::mean(difference, both)[0];
}

TEST(ReplayMosaic, AScanRecordedLiveAndPlayedIntoAMosaickerGivesTheSameMosaic) {
  const std::string dir = "/tmp/endoscan_replay_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string port = std::to_string(20000 + (getpid() * 7 + endoscan::test::random_domain_id()) % 20000);
  const std::string launch_file = endoscan::test::write_launch_file(
      std::string(ENDOSCAN_SOURCE_DIR) + "/bringup/sim_one_box.yaml", dir + "/launch.yaml",
      {{"sim", {{"pcle.port", port}}},
       {"pcle_bridge", {{"port", port}}},
       {"mosaicker", {{"save_dir", dir + "/live"}}},
       {"fusion3d", {{"export_dir", dir + "/fusion"}}},
       {"viewer", {{"port", "0"}}}});
  const int domain = endoscan::test::random_domain_id();
  const std::map<std::string, std::string> environment = {{"ROS_DOMAIN_ID", std::to_string(domain)},
                                                          {"ROS_LOCALHOST_ONLY", "1"}};
  auto live_shifts = std::make_unique<ShiftLog>(domain, "live_shifts");

  // Live: the whole system, the recorder beside it, one short spiral.
  ChildProcess launch({ENDOSCAN_EXE, "launch", launch_file}, environment);
  std::vector<std::string> record_args = {ENDOSCAN_EXE, "record", "-o", dir + "/scan.mcap"};
  record_args.insert(record_args.end(), kMosaickerInputs.begin(), kMosaickerInputs.end());
  ChildProcess recorder(record_args, environment);
  ChildProcess scan({ENDOSCAN_EXE, "scan", "--target-px", "330,230", "--pattern", "spiral", "--width-mm", "0.6",
                     "--region", "replayed", "--timeout-s", "150", "--ready-timeout-s", "120"},
                    environment);
  ASSERT_EQ(scan.wait(280.0), 0) << scan.output() << launch.output();
  recorder.signal(SIGINT);
  ASSERT_EQ(recorder.wait(20.0), 0) << recorder.output();
  launch.signal(SIGINT);
  launch.wait(30.0);
  const auto live_positions = live_shifts->positions_um();
  live_shifts.reset();
  const SavedMosaic live = load_mosaic(dir + "/live", "replayed");
  ASSERT_FALSE(live.image.empty()) << launch.output();

  // Replay: a mosaicker alone, fed by the recording at its recorded pace.
  ChildProcess mosaicker({ENDOSCAN_EXE, "run", "mosaicker", "--params", mosaicker_params(), "-p",
                          "save_dir:=" + dir + "/replay"},
                         environment);
  ShiftLog replay_shifts(domain, "replay_shifts");
  ChildProcess play({ENDOSCAN_EXE, "play", dir + "/scan.mcap", "--delay", "2"}, environment);
  ASSERT_EQ(play.wait(240.0), 0) << play.output();
  mosaicker.signal(SIGINT);
  ASSERT_EQ(mosaicker.wait(30.0), 0) << mosaicker.output();
  const SavedMosaic replay = load_mosaic(dir + "/replay", "replayed");
  ASSERT_FALSE(replay.image.empty()) << mosaicker.output() << play.output();

  const int live_frames = live.info["frame_count"].as<int>();
  const int replay_frames = replay.info["frame_count"].as<int>();
  std::printf("live: %d frames %dx%d px; replay: %d frames %dx%d px\n", live_frames, live.image.cols,
              live.image.rows, replay_frames, replay.image.cols, replay.image.rows);
  EXPECT_GT(live_frames, 500);
  EXPECT_NEAR(replay_frames, live_frames, live_frames / 100.0 + 2.0);
  // Frame by frame: the live and the replayed mosaicker placed each frame at the same spot, up
  // to what the arrival order of camera poses against frames changes (the camera's pull).
  const auto differences = position_differences_um(live_positions, replay_shifts.positions_um());
  ASSERT_GT(differences.size(), live_positions.size() * 95 / 100) << "frames placed in both";
  const double median_um = differences[differences.size() / 2];
  const double p95_um = differences[differences.size() * 95 / 100];
  const double mean_dn = aligned_mean_difference_dn(live, replay);
  std::printf("replay vs live: %zu frames placed in both; position difference median %.2f um, p95 %.2f um, "
              "max %.2f um; mosaics %dx%d vs %dx%d px, mean |difference| %.2f DN where both cover\n",
              differences.size(), median_um, p95_um, differences.back(), live.image.cols, live.image.rows,
              replay.image.cols, replay.image.rows, mean_dn);
  // Two runs here gave 0.47 / 1.08 um and 1.21 / 3.29 um (median / p95): the bounds are a
  // tenth and a quarter of the 30 um accuracy target. The pixels follow the positions: a frame
  // placed 1-4 px elsewhere changes the fibre texture's pixels by a few DN (1.65 and 4.15 DN),
  // a wrong mosaic by tens.
  EXPECT_LT(median_um, 3.0);
  EXPECT_LT(p95_um, 8.0);
  EXPECT_LT(mean_dn, 8.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
