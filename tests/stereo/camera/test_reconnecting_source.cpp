// A camera missing at start-up, or a recording that appears later, is retried until it
// works; a finished recording is not replayed; a waiting grab can be interrupted.
#include "video_fixtures.hpp"

#include "endoscan/stereo/reconnecting_source.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

namespace endoscan::stereo {
namespace {

using core::Status;

// A camera that delivers `frames_per_session` pairs, then stops (a pulled cable), and
// refuses the first `failed_opens` attempts to open it.
class FlakyCamera : public StereoSource {
 public:
  FlakyCamera(int failed_opens, int frames_per_session)
      : failed_opens_(failed_opens), frames_per_session_(frames_per_session) {}
  Status open() override {
    if (failed_opens_-- > 0) return Status::error("/dev/video_flaky does not exist");
    open_ = true;
    delivered_ = 0;
    return Status::ok();
  }
  Status grab(StereoPair* pair) override {
    if (!open_) return Status::error("not open");
    if (delivered_ == frames_per_session_) {
      open_ = false;
      return Status::error("/dev/video_flaky stopped delivering frames");
    }
    pair->left = test::id_frame(next_id_);
    pair->right = test::id_frame(next_id_ + 100);
    ++next_id_;
    ++delivered_;
    return Status::ok();
  }
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  std::string describe() const override { return "flaky camera"; }

 private:
  int failed_opens_;
  int frames_per_session_;
  int delivered_ = 0;
  int next_id_ = 0;
  bool open_ = false;
};

class Reconnecting : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::make_temp_dir("reconnect"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<ReconnectingSource> make(bool loop, double retry_period_s) {
    StereoSourceOptions options;
    options.kind = SourceKind::kVideoFiles;
    options.left = dir_ + "/left.avi";
    options.right = dir_ + "/right.avi";
    options.loop = loop;
    ReconnectOptions reconnect;
    reconnect.retry_period_s = retry_period_s;
    reconnect.log_warning = [this](const std::string& line) { log("warn", line); };
    reconnect.log_info = [this](const std::string& line) { log("info", line); };
    return std::make_unique<ReconnectingSource>(make_stereo_source(options), reconnect);
  }
  void write_files(int frames) {
    // Written under another name and renamed, so the source never sees a half-written file.
    ASSERT_TRUE(test::write_video(dir_ + "/tmp_l.avi", test::id_frames(0, frames)));
    ASSERT_TRUE(test::write_video(dir_ + "/tmp_r.avi", test::id_frames(50, frames)));
    std::filesystem::rename(dir_ + "/tmp_l.avi", dir_ + "/left.avi");
    std::filesystem::rename(dir_ + "/tmp_r.avi", dir_ + "/right.avi");
  }
  void log(const std::string& level, const std::string& line) {
    std::lock_guard<std::mutex> lock(mutex_);
    lines_.push_back(level + ": " + line);
  }
  int count(const std::string& level) {
    std::lock_guard<std::mutex> lock(mutex_);
    int n = 0;
    for (const auto& line : lines_) n += line.rfind(level + ": ", 0) == 0 ? 1 : 0;
    return n;
  }

  std::string dir_;
  std::mutex mutex_;
  std::vector<std::string> lines_;
};

TEST_F(Reconnecting, MissingAtFirstThenRecoversWhenTheFilesAppear) {
  auto source = make(false, 0.02);
  EXPECT_FALSE(source->open().is_ok());
  StereoPair pair;
  for (int i = 0; i < 3; ++i) {
    const Status status = source->grab(&pair);
    ASSERT_FALSE(status.is_ok());
    EXPECT_NE(status.message().find("left.avi"), std::string::npos) << status.message();
  }
  EXPECT_EQ(source->open_attempts(), 4);
  EXPECT_EQ(count("warn"), 4) << "one warning per failed attempt";
  write_files(5);
  Status status = Status::error("not tried");
  for (int attempt = 0; attempt < 100 && !status.is_ok(); ++attempt) status = source->grab(&pair);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(test::decode_id(pair.left), 0);
  EXPECT_EQ(test::decode_id(pair.right), 50);
  EXPECT_EQ(count("info"), 1);
  ASSERT_TRUE(source->grab(&pair).is_ok());
  EXPECT_EQ(test::decode_id(pair.left), 1);
}

TEST_F(Reconnecting, CameraThatStopsDeliveringIsReopenedAndFramesFlowAgain) {
  ReconnectOptions options;
  options.retry_period_s = 0.01;
  options.log_warning = [this](const std::string& line) { log("warn", line); };
  options.log_info = [this](const std::string& line) { log("info", line); };
  ReconnectingSource source(std::make_unique<FlakyCamera>(2, 3), options);
  std::vector<int> ids;
  int failures = 0;
  for (int call = 0; call < 40 && ids.size() < 9; ++call) {
    StereoPair pair;
    if (source.grab(&pair).is_ok()) {
      ids.push_back(test::decode_id(pair.left));
      EXPECT_EQ(test::decode_id(pair.right), ids.back() + 100);
    } else {
      ++failures;
    }
  }
  ASSERT_EQ(ids.size(), 9U) << "three sessions of three frames";
  for (int i = 0; i < 9; ++i) EXPECT_EQ(ids[i], i);
  EXPECT_EQ(failures, 4) << "two refused opens, then two lost sessions";
  EXPECT_EQ(source.open_attempts(), 5);
  EXPECT_EQ(count("warn"), 4);
  EXPECT_EQ(count("info"), 3) << "opened once, reconnected twice";
}

TEST_F(Reconnecting, FinishedRecordingIsNotReopened) {
  write_files(3);
  auto source = make(false, 0.02);
  ASSERT_TRUE(source->open().is_ok());
  StereoPair pair;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(source->grab(&pair).is_ok()) << i;
  EXPECT_FALSE(source->grab(&pair).is_ok());
  ASSERT_TRUE(source->finished());
  EXPECT_FALSE(source->grab(&pair).is_ok());
  EXPECT_EQ(source->open_attempts(), 1);
}

TEST_F(Reconnecting, InterruptWakesAGrabWaitingForItsNextAttempt) {
  auto source = make(false, 3600.0);
  EXPECT_FALSE(source->open().is_ok());
  std::thread stopper([&source] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    source->interrupt();
  });
  StereoPair pair;
  const Status status = source->grab(&pair);  // would wait an hour without interrupt()
  stopper.join();
  ASSERT_FALSE(status.is_ok());
  EXPECT_EQ(status.message(), "interrupted");
  EXPECT_EQ(source->open_attempts(), 1);
}

}  // namespace
}  // namespace endoscan::stereo
