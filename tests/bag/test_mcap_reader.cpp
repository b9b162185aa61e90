// The reader on whole files of every compression, and on the damaged files a recording can
// leave behind: cut off anywhere (a killed recorder, a full disk), a flipped bit, not MCAP.

#include "endoscan/bag/mcap_reader.hpp"
#include "mcap_test_file.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

namespace endoscan::bag::test {
namespace {

std::vector<WrittenMessage> read_back(McapReader& reader, core::Status* status,
                                      McapReadReport* report = nullptr) {
  std::vector<WrittenMessage> out;
  *status = reader.read_messages(
      [&](const McapMessageView& m) {
        out.push_back({m.channel_id, m.log_time_ns, m.publish_time_ns,
                       std::vector<std::uint8_t>(m.data, m.data + m.size)});
        return true;
      },
      report);
  return out;
}

void expect_same(const std::vector<WrittenMessage>& got, const std::vector<WrittenMessage>& want,
                 std::size_t count) {
  ASSERT_GE(want.size(), count);
  ASSERT_EQ(got.size(), count);
  for (std::size_t i = 0; i < count; ++i) {
    EXPECT_EQ(got[i].channel, want[i].channel) << i;
    EXPECT_EQ(got[i].log_time_ns, want[i].log_time_ns) << i;
    EXPECT_EQ(got[i].publish_time_ns, want[i].publish_time_ns) << i;
    EXPECT_EQ(got[i].data, want[i].data) << i;
  }
}

void copy_prefix(const std::string& from, const std::string& to, std::size_t bytes) {
  std::ifstream in(from, std::ios::binary);
  std::vector<char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  data.resize(std::min(bytes, data.size()));
  std::ofstream(to, std::ios::binary).write(data.data(), static_cast<std::streamsize>(data.size()));
}

class ReaderRoundTrip : public ::testing::TestWithParam<ChunkCompression> {};

TEST_P(ReaderRoundTrip, GivesBackEveryMessageSchemaChannelAndTheStatistics) {
  TempDir dir;
  const auto messages = make_messages(90);
  const std::string path = dir.file("round.mcap");
  write_file(path, messages, small_chunks(GetParam()));
  McapReader reader;
  ASSERT_TRUE(reader.open(path).is_ok());
  EXPECT_EQ(reader.profile(), "ros2");
  EXPECT_EQ(reader.library(), "endoscan");
  ASSERT_TRUE(reader.statistics().has_value());
  EXPECT_EQ(reader.statistics()->message_count, 90U);
  EXPECT_GE(reader.statistics()->chunk_count, 5U);
  ASSERT_EQ(reader.channels().size(), 2U);
  EXPECT_EQ(reader.channels().at(0).topic, "/pose");
  EXPECT_EQ(reader.channels().at(0).metadata.at("offered_qos_profiles"), "- depth: 1");
  ASSERT_NE(reader.schema_of(reader.channels().at(1)), nullptr);
  EXPECT_EQ(reader.schema_of(reader.channels().at(1))->data, "uint8[] data\n");
  core::Status status;
  McapReadReport report;
  const auto got = read_back(reader, &status, &report);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_TRUE(report.reached_data_end);
  expect_same(got, messages, messages.size());
}

INSTANTIATE_TEST_SUITE_P(Compressions, ReaderRoundTrip,
                         ::testing::Values(ChunkCompression::kNone, ChunkCompression::kLz4,
                                           ChunkCompression::kZstd),
                         [](const auto& info) {
                           const std::string name = mcap_name(info.param);
                           return name.empty() ? std::string("none") : name;
                         });

TEST(McapReader, ACutOffFileGivesEveryCompleteChunkThenSaysWhereItStops) {
  TempDir dir;
  const auto messages = make_messages(90);
  const std::string whole = dir.file("whole.mcap");
  write_file(whole, messages, small_chunks(ChunkCompression::kZstd));
  const auto size = static_cast<std::size_t>(std::filesystem::file_size(whole));
  std::size_t previous = 0;
  // Every cut from inside the header to the last byte: never a crash, always a prefix.
  for (std::size_t cut = 20; cut < size; cut += 97) {
    const std::string cut_path = dir.file("cut.mcap");
    copy_prefix(whole, cut_path, cut);
    McapReader reader;
    const core::Status opened = reader.open(cut_path);
    if (!opened) {
      EXPECT_NE(opened.message().find("cut off"), std::string::npos) << opened.message();
      continue;
    }
    core::Status status;
    const auto got = read_back(reader, &status);
    if (status) {
      // Cut inside the summary: the data section, up to DataEnd, is all there.
      EXPECT_EQ(got.size(), messages.size()) << "cut at " << cut;
    } else {
      EXPECT_NE(status.message().find("cut off"), std::string::npos) << status.message();
    }
    expect_same(got, messages, got.size());
    EXPECT_GE(got.size(), previous) << "a longer file never gives fewer messages";
    previous = got.size();
  }
  EXPECT_GE(previous, 80U) << "the last cuts lose at most the last chunk";
}

TEST(McapReader, AFlippedBitInAChunkIsACrcErrorNotWrongData) {
  TempDir dir;
  const auto messages = make_messages(30);
  const std::string path = dir.file("flip.mcap");
  write_file(path, messages, small_chunks(ChunkCompression::kNone));
  {
    std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
    file.seekp(400);  // inside the first chunk's message bytes
    char byte = 0;
    file.seekg(400);
    file.read(&byte, 1);
    byte = static_cast<char>(byte ^ 0x10);
    file.seekp(400);
    file.write(&byte, 1);
  }
  McapReader reader;
  ASSERT_TRUE(reader.open(path).is_ok());
  core::Status status;
  const auto got = read_back(reader, &status);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("CRC"), std::string::npos) << status.message();
  EXPECT_TRUE(got.empty());
}

TEST(McapReader, AFileThatIsNotMcapIsSaidToBeSo) {
  TempDir dir;
  const std::string path = dir.file("not.mcap");
  std::ofstream(path) << "#ROSBAG V2.0\nthis is not an MCAP file at all";
  McapReader reader;
  const core::Status status = reader.open(path);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("is not an MCAP file"), std::string::npos) << status.message();
  const std::string empty = dir.file("empty.mcap");
  { std::ofstream touch(empty); }
  EXPECT_FALSE(McapReader().open(empty).is_ok());
  EXPECT_FALSE(McapReader().open(dir.file("missing.mcap")).is_ok());
}

TEST(McapReader, AHugeLengthFieldIsRejectedBeforeAnyAllocation) {
  TempDir dir;
  const std::string path = dir.file("huge.mcap");
  std::string bytes(kMcapMagic, kMcapMagicSize);
  bytes += '\x01';
  bytes += std::string("\xff\xff\xff\xff\xff\xff\xff\x7f", 8);
  std::ofstream(path, std::ios::binary) << bytes;
  McapReader reader;
  const core::Status status = reader.open(path);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("runs past the end"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace endoscan::bag::test
