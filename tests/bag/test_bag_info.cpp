// bag info's summary of a recording and bag recover's rewrite of a cut-off one.

#include "endoscan/bag/bag_info.hpp"
#include "endoscan/bag/mcap_reader.hpp"
#include "mcap_test_file.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

namespace endoscan::bag::test {
namespace {

TEST(BagInfo, CountsTopicsRatesAndDurationLikeRos2BagInfo) {
  TempDir dir;
  const std::string path = dir.file("info.mcap");
  write_file(path, make_messages(91), small_chunks(ChunkCompression::kZstd));
  BagSummary summary;
  ASSERT_TRUE(summarize_bag(path, &summary).is_ok());
  EXPECT_TRUE(summary.complete);
  EXPECT_EQ(summary.message_count, 91U);
  EXPECT_EQ(summary.end_ns - summary.start_ns, 900'000'000U);
  ASSERT_EQ(summary.topics.size(), 2U);
  EXPECT_EQ(summary.topics[0].topic, "/image");
  EXPECT_EQ(summary.topics[0].count, 30U);
  EXPECT_NEAR(summary.topics[0].rate_hz(), 100.0 / 3.0, 1e-6);
  EXPECT_EQ(summary.topics[1].type, "geometry_msgs/msg/Point");
  EXPECT_NEAR(summary.topics[1].rate_hz(), 60.0 / 0.9, 1e-6);  // 61 poses over 0.9 s
  const std::string text = format_bag_summary(summary);
  EXPECT_NE(text.find("Duration:          0.900000000s"), std::string::npos) << text;
  EXPECT_NE(text.find("Topic: /pose | Type: geometry_msgs/msg/Point | Count: 61 | Rate: 66.67 Hz | "
                      "Serialization Format: cdr"), std::string::npos) << text;
  EXPECT_EQ(text.find("Incomplete"), std::string::npos);
}

TEST(BagRecover, RewritesACutOffRecordingIntoACompleteFileWithWhatWasReadable) {
  TempDir dir;
  const auto messages = make_messages(90);
  const std::string whole = dir.file("whole.mcap");
  write_file(whole, messages, small_chunks(ChunkCompression::kLz4));
  const auto size = std::filesystem::file_size(whole);
  const std::string cut = dir.file("cut.mcap");
  {
    std::ifstream in(whole, std::ios::binary);
    std::vector<char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary).write(data.data(), static_cast<std::streamsize>(size * 2 / 3));
  }
  BagSummary damaged;
  ASSERT_TRUE(summarize_bag(cut, &damaged).is_ok());
  EXPECT_FALSE(damaged.complete);
  EXPECT_NE(format_bag_summary(damaged).find("endoscan bag recover"), std::string::npos);

  const std::string fixed = dir.file("fixed.mcap");
  RecoverReport report;
  ASSERT_TRUE(recover_bag(cut, fixed, McapWriterOptions{}, &report).is_ok());
  EXPECT_EQ(report.messages, damaged.message_count);
  EXPECT_GT(report.messages, 40U);
  EXPECT_FALSE(report.stopped_because.empty());
  EXPECT_FALSE(std::filesystem::exists(fixed + ".part"));
  BagSummary recovered;
  ASSERT_TRUE(summarize_bag(fixed, &recovered).is_ok());
  EXPECT_TRUE(recovered.complete) << recovered.damage;
  EXPECT_EQ(recovered.message_count, report.messages);
  ASSERT_EQ(recovered.topics.size(), 2U);
  McapReader reader;
  ASSERT_TRUE(reader.open(fixed).is_ok());
  EXPECT_EQ(reader.channels().at(0).metadata.at("offered_qos_profiles"), "- depth: 1");
  std::size_t index = 0;
  ASSERT_TRUE(reader.read_messages([&](const McapMessageView& m) {
    const WrittenMessage& want = messages.at(index++);
    EXPECT_EQ(std::vector<std::uint8_t>(m.data, m.data + m.size), want.data);
    EXPECT_EQ(m.log_time_ns, want.log_time_ns);
    return true;
  }).is_ok());
  EXPECT_EQ(index, report.messages);
}

TEST(BagRecover, RefusesToOverwriteItsInputAndNonMcapInput) {
  TempDir dir;
  const std::string path = dir.file("a.mcap");
  write_file(path, make_messages(5), small_chunks(ChunkCompression::kNone));
  RecoverReport report;
  EXPECT_FALSE(recover_bag(path, path, McapWriterOptions{}, &report).is_ok());
  const std::string text = dir.file("t.txt");
  std::ofstream(text) << "hello";
  const core::Status status = recover_bag(text, dir.file("out.mcap"), McapWriterOptions{}, &report);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("not an MCAP file"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.file("out.mcap")));
}

}  // namespace
}  // namespace endoscan::bag::test
