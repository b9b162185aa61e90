#pragma once
// A small recording written by our writer, shared by the MCAP tests.

#include "endoscan/bag/mcap_writer.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace endoscan::bag::test {

struct WrittenMessage {
  std::uint16_t channel;
  std::uint64_t log_time_ns, publish_time_ns;
  std::vector<std::uint8_t> data;
};

/// A temporary directory removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    path_ = std::filesystem::temp_directory_path() /
            ("endoscan_mcap_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// `count` messages on two channels (a "pose" every step, an "image" of 3000 bytes every
/// third), 10 ms apart, whose bytes depend on their index, so any mix-up shows.
inline std::vector<WrittenMessage> make_messages(int count) {
  std::vector<WrittenMessage> messages;
  const std::uint64_t start_ns = 1'765'700'000'000'000'000ULL;
  for (int i = 0; i < count; ++i) {
    const bool image = i % 3 == 2;
    WrittenMessage message{static_cast<std::uint16_t>(image ? 1 : 0),
                           start_ns + static_cast<std::uint64_t>(i) * 10'000'000ULL,
                           start_ns + static_cast<std::uint64_t>(i) * 10'000'000ULL - 1000, {}};
    message.data.resize(image ? 3000 : 60);
    for (std::size_t b = 0; b < message.data.size(); ++b) {
      message.data[b] = static_cast<std::uint8_t>((i * 31 + static_cast<int>(b)) & 0xFF);
    }
    message.data[0] = 0;  // the CDR encapsulation header, as ROS 2 payloads start
    message.data[1] = 1;
    messages.push_back(std::move(message));
  }
  return messages;
}

/// Writes `messages` with two schemas and two channels ("/pose", "/image").
inline void write_file(const std::string& path, const std::vector<WrittenMessage>& messages,
                       const McapWriterOptions& options) {
  McapWriter writer;
  ASSERT_TRUE(writer.open(path, options).is_ok());
  std::uint16_t pose_schema = 0;
  std::uint16_t image_schema = 0;
  std::uint16_t channel = 0;
  ASSERT_TRUE(writer.add_schema("geometry_msgs/msg/Point", "ros2msg", "float64 x\nfloat64 y\nfloat64 z\n",
                                &pose_schema).is_ok());
  ASSERT_TRUE(writer.add_schema("std_msgs/msg/UInt8MultiArray", "ros2msg", "uint8[] data\n", &image_schema).is_ok());
  ASSERT_TRUE(writer.add_channel(pose_schema, "/pose", "cdr", {{"offered_qos_profiles", "- depth: 1"}}, &channel).is_ok());
  ASSERT_EQ(channel, 0);
  ASSERT_TRUE(writer.add_channel(image_schema, "/image", "cdr", {}, &channel).is_ok());
  ASSERT_EQ(channel, 1);
  for (const WrittenMessage& m : messages) {
    ASSERT_TRUE(writer.write(m.channel, m.log_time_ns, m.publish_time_ns, m.data.data(), m.data.size()).is_ok());
  }
  ASSERT_TRUE(writer.close().is_ok());
}

/// Small chunks (about 8 messages each), so a test file has many.
inline McapWriterOptions small_chunks(ChunkCompression compression) {
  McapWriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = 8000;
  options.chunk_max_duration_ns = 0;
  return options;
}

}  // namespace endoscan::bag::test
