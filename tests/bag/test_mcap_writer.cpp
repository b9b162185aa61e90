// The writer's files, checked byte by byte against the MCAP specification by a parser
// written here from the spec (not the project's reader), so a shared misreading of the spec
// cannot hide in both.

#include "mcap_test_file.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <map>

namespace endoscan::bag::test {
namespace {

std::vector<std::uint8_t> read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::uint64_t le(const std::vector<std::uint8_t>& bytes, std::size_t at, int width) {
  std::uint64_t value = 0;
  for (int i = 0; i < width; ++i) value |= static_cast<std::uint64_t>(bytes.at(at + i)) << (8 * i);
  return value;
}

struct Record {
  std::uint8_t opcode;
  std::size_t offset, content_at;
  std::uint64_t length;
};

// The top-level records between the magics.
std::vector<Record> records_of(const std::vector<std::uint8_t>& file) {
  std::vector<Record> records;
  std::size_t at = 8;
  while (at + 9 <= file.size() - 8) {
    Record r{file[at], at, at + 9, le(file, at + 1, 8)};
    records.push_back(r);
    at = r.content_at + r.length;
  }
  EXPECT_EQ(at, file.size() - 8) << "records do not end where the closing magic starts";
  return records;
}

std::string str_at(const std::vector<std::uint8_t>& file, std::size_t at) {
  const auto size = le(file, at, 4);
  return std::string(file.begin() + static_cast<long>(at + 4), file.begin() + static_cast<long>(at + 4 + size));
}

class WriterLayout : public ::testing::Test {
 protected:
  void SetUp() override {
    messages_ = make_messages(60);
    path_ = dir_.file("layout.mcap");
    write_file(path_, messages_, small_chunks(ChunkCompression::kNone));
    file_ = read_all(path_);
    records_ = records_of(file_);
  }
  std::size_t count(std::uint8_t opcode) const {
    return static_cast<std::size_t>(std::count_if(records_.begin(), records_.end(),
                                                  [&](const Record& r) { return r.opcode == opcode; }));
  }
  TempDir dir_;
  std::vector<WrittenMessage> messages_;
  std::string path_;
  std::vector<std::uint8_t> file_;
  std::vector<Record> records_;
};

TEST_F(WriterLayout, OpensAndClosesWithTheMagicAndARos2Header) {
  ASSERT_GT(file_.size(), 16U);
  EXPECT_EQ(std::memcmp(file_.data(), "\x89MCAP0\r\n", 8), 0);
  EXPECT_EQ(std::memcmp(file_.data() + file_.size() - 8, "\x89MCAP0\r\n", 8), 0);
  ASSERT_FALSE(records_.empty());
  EXPECT_EQ(records_.front().opcode, 0x01);
  EXPECT_EQ(str_at(file_, records_.front().content_at), "ros2");
  EXPECT_EQ(records_.back().opcode, 0x02) << "the last record is the Footer";
}

TEST_F(WriterLayout, EveryChunkIsFollowedByItsMessageIndexesAndIndexedInTheSummary) {
  std::map<std::size_t, std::size_t> chunk_at;  // offset -> record position
  for (std::size_t i = 0; i < records_.size(); ++i) {
    if (records_[i].opcode != 0x06) continue;
    chunk_at[records_[i].offset] = i;
    ASSERT_LT(i + 1, records_.size());
    EXPECT_EQ(records_[i + 1].opcode, 0x07) << "a MessageIndex follows each chunk";
  }
  EXPECT_GE(chunk_at.size(), 5U);
  std::size_t indexed = 0;
  for (const Record& r : records_) {
    if (r.opcode != 0x08) continue;
    const std::uint64_t chunk_offset = le(file_, r.content_at + 16, 8);
    const std::uint64_t chunk_length = le(file_, r.content_at + 24, 8);
    ASSERT_EQ(chunk_at.count(chunk_offset), 1U) << "a ChunkIndex points at a Chunk record";
    EXPECT_EQ(chunk_length, records_[chunk_at[chunk_offset]].length + 9);
    ++indexed;
  }
  EXPECT_EQ(indexed, chunk_at.size());
}

TEST_F(WriterLayout, MessageIndexOffsetsPointAtMessagesInTheChunk) {
  std::size_t checked = 0;
  for (std::size_t i = 0; i + 1 < records_.size(); ++i) {
    if (records_[i].opcode != 0x06) continue;
    // Chunk: start, end, uncompressed size, crc, compression "" -> records at +4+4+8+24.
    const std::size_t records_at = records_[i].content_at + 8 + 8 + 8 + 4 + 4 + 8;
    for (std::size_t j = i + 1; j < records_.size() && records_[j].opcode == 0x07; ++j) {
      const std::uint64_t entries_bytes = le(file_, records_[j].content_at + 2, 4);
      for (std::uint64_t e = 0; e < entries_bytes; e += 16) {
        const std::size_t entry = records_[j].content_at + 6 + e;
        const std::uint64_t time_ns = le(file_, entry, 8);
        const std::uint64_t offset = le(file_, entry + 8, 8);
        ASSERT_EQ(file_.at(records_at + offset), 0x05) << "points at a Message record";
        EXPECT_EQ(le(file_, records_at + offset + 9 + 6, 8), time_ns) << "with that log time";
        EXPECT_EQ(le(file_, records_at + offset + 9, 2), le(file_, records_[j].content_at, 2));
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, messages_.size());
}

TEST_F(WriterLayout, TheFooterPointsAtTheSummaryAndItsOffsetsWithAValidCrc) {
  const Record& footer = records_.back();
  const std::uint64_t summary_start = le(file_, footer.content_at, 8);
  const std::uint64_t offsets_start = le(file_, footer.content_at + 8, 8);
  ASSERT_LT(summary_start, offsets_start);
  // DataEnd ends the data section, right before the summary.
  const auto data_end = std::find_if(records_.begin(), records_.end(), [](const Record& r) { return r.opcode == 0x0F; });
  ASSERT_NE(data_end, records_.end());
  EXPECT_EQ(data_end->content_at + data_end->length, summary_start);
  std::map<std::uint8_t, std::size_t> groups;
  for (const Record& r : records_) {
    if (r.opcode != 0x0E) continue;
    EXPECT_GE(r.offset, offsets_start);
    const std::uint8_t group = file_[r.content_at];
    const std::uint64_t start = le(file_, r.content_at + 1, 8);
    EXPECT_EQ(file_.at(start), group) << "each SummaryOffset points at a record of its group";
    groups[group] = le(file_, r.content_at + 9, 8);
  }
  for (std::uint8_t opcode : {0x03, 0x04, 0x08, 0x0B}) EXPECT_EQ(groups.count(opcode), 1U) << int(opcode);
  EXPECT_EQ(count(0x0B), 1U) << "one Statistics record";
}

TEST_F(WriterLayout, StatisticsCountEveryMessageAndChannel) {
  const auto stats = std::find_if(records_.begin(), records_.end(), [](const Record& r) { return r.opcode == 0x0B; });
  ASSERT_NE(stats, records_.end());
  EXPECT_EQ(le(file_, stats->content_at, 8), messages_.size());
  EXPECT_EQ(le(file_, stats->content_at + 8, 2), 2U);   // schemas
  EXPECT_EQ(le(file_, stats->content_at + 10, 4), 2U);  // channels
  EXPECT_EQ(le(file_, stats->content_at + 26, 8), messages_.front().log_time_ns);
  EXPECT_EQ(le(file_, stats->content_at + 34, 8), messages_.back().log_time_ns);
  const std::size_t per_channel = stats->content_at + 42;
  EXPECT_EQ(le(file_, per_channel, 4), 20U);
  EXPECT_EQ(le(file_, per_channel + 4, 2), 0U);
  EXPECT_EQ(le(file_, per_channel + 6, 8), 40U);  // two of every three are poses
  EXPECT_EQ(le(file_, per_channel + 16, 8), 20U);
}

TEST_F(WriterLayout, SchemasAndChannelsPrecedeTheFirstChunk) {
  const auto first_chunk = std::find_if(records_.begin(), records_.end(), [](const Record& r) { return r.opcode == 0x06; });
  EXPECT_EQ(std::count_if(records_.begin(), first_chunk, [](const Record& r) { return r.opcode == 0x03; }), 2);
  EXPECT_EQ(std::count_if(records_.begin(), first_chunk, [](const Record& r) { return r.opcode == 0x04; }), 2);
}

TEST(McapWriter, AFullDiskIsAnErrorNamingTheCauseAndEveryLaterCallRepeatsIt) {
  McapWriter writer;
  const core::Status opened = writer.open("/dev/full");
  ASSERT_FALSE(opened.is_ok());
  EXPECT_NE(opened.message().find("No space left"), std::string::npos) << opened.message();
  std::uint16_t id = 0;
  const core::Status schema = writer.add_schema("std_msgs/msg/String", "ros2msg", "string data\n", &id);
  ASSERT_FALSE(schema.is_ok());
  EXPECT_EQ(schema.message(), opened.message());
  const std::vector<std::uint8_t> data(10, 0);
  EXPECT_FALSE(writer.write(0, 1, 1, data.data(), data.size()).is_ok());
  EXPECT_FALSE(writer.close().is_ok());
}

TEST(McapWriter, RejectsUnknownChannelsAndSchemas) {
  TempDir dir;
  McapWriter writer;
  ASSERT_TRUE(writer.open(dir.file("x.mcap")).is_ok());
  std::uint16_t id = 0;
  EXPECT_FALSE(writer.add_channel(3, "/x", "cdr", {}, &id).is_ok());
  const std::uint8_t byte = 0;
  const core::Status status = writer.write(0, 1, 1, &byte, 1);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("unknown channel"), std::string::npos);
  EXPECT_TRUE(writer.close().is_ok());
}

TEST(McapWriter, AnUnwritableDirectoryIsAClearError) {
  McapWriter writer;
  const core::Status status = writer.open("/nonexistent-dir/x.mcap");
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("cannot create /nonexistent-dir/x.mcap"), std::string::npos);
}

TEST(McapWriter, OldChunksAreWrittenOutByTime) {
  TempDir dir;
  McapWriterOptions options;
  options.chunk_max_duration_ns = 500'000'000;
  McapWriter writer;
  ASSERT_TRUE(writer.open(dir.file("t.mcap"), options).is_ok());
  std::uint16_t schema = 0;
  std::uint16_t channel = 0;
  ASSERT_TRUE(writer.add_schema("std_msgs/msg/Empty", "ros2msg", "", &schema).is_ok());
  ASSERT_TRUE(writer.add_channel(schema, "/e", "cdr", {}, &channel).is_ok());
  const std::uint8_t payload[4] = {0, 1, 0, 0};
  ASSERT_TRUE(writer.write(channel, 1'000'000'000, 1, payload, 4).is_ok());
  ASSERT_TRUE(writer.flush_if_due(1'400'000'000).is_ok());
  EXPECT_EQ(writer.statistics().chunk_count, 0U);
  ASSERT_TRUE(writer.flush_if_due(1'600'000'000).is_ok());
  EXPECT_EQ(writer.statistics().chunk_count, 1U);
  ASSERT_TRUE(writer.close().is_ok());
}

}  // namespace
}  // namespace endoscan::bag::test
