// Tests for qos: ROS 2's presets (rmw/qos_profiles.h), their spellings, and the Fast DDS
// writer/reader QoS each profile becomes.

#include "endoscan/core/context.hpp"
#include "endoscan/core/qos.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace endoscan::core {
namespace {

namespace dds = eprosima::fastdds::dds;

TEST(QosPresets, DefaultIsReliableVolatileKeepLast10) {
  const QosProfile qos = QosProfile::default_profile();
  EXPECT_EQ(qos.reliability, Reliability::kReliable);
  EXPECT_EQ(qos.durability, Durability::kVolatile);
  EXPECT_EQ(qos.history, History::kKeepLast);
  EXPECT_EQ(qos.depth, 10U);
  // A default-constructed profile is the ROS 2 default too.
  EXPECT_TRUE(QosProfile{} == qos);
}

TEST(QosPresets, SensorDataIsBestEffortVolatileKeepLast5) {
  const QosProfile qos = QosProfile::sensor_data();
  EXPECT_EQ(qos.reliability, Reliability::kBestEffort);
  EXPECT_EQ(qos.durability, Durability::kVolatile);
  EXPECT_EQ(qos.history, History::kKeepLast);
  EXPECT_EQ(qos.depth, 5U);
}

TEST(QosPresets, LatchedIsReliableTransientLocalKeepLast1) {
  const QosProfile qos = QosProfile::latched();
  EXPECT_EQ(qos.reliability, Reliability::kReliable);
  EXPECT_EQ(qos.durability, Durability::kTransientLocal);
  EXPECT_EQ(qos.history, History::kKeepLast);
  EXPECT_EQ(qos.depth, 1U);
}

TEST(QosPresets, CommandIsReliableVolatileDepth1) {
  const QosProfile qos = QosProfile::command();
  EXPECT_EQ(qos.reliability, Reliability::kReliable);
  EXPECT_EQ(qos.durability, Durability::kVolatile);
  EXPECT_EQ(qos.history, History::kKeepLast);
  EXPECT_EQ(qos.depth, 1U);
}

TEST(QosPresets, WithDepthChangesOnlyTheDepth) {
  const QosProfile base = QosProfile::sensor_data();
  const QosProfile deeper = base.with_depth(100);
  EXPECT_EQ(deeper.depth, 100U);
  EXPECT_EQ(deeper.reliability, base.reliability);
  EXPECT_EQ(deeper.durability, base.durability);
  EXPECT_EQ(deeper.history, base.history);
  EXPECT_EQ(base.depth, 5U) << "with_depth must not modify the original";
}

TEST(QosPresets, EqualityComparesEveryField) {
  const QosProfile base = QosProfile::default_profile();
  QosProfile other = base;
  EXPECT_TRUE(base == other);
  other.reliability = Reliability::kBestEffort;
  EXPECT_FALSE(base == other);
  other = base;
  other.durability = Durability::kTransientLocal;
  EXPECT_FALSE(base == other);
  other = base;
  other.history = History::kKeepAll;
  EXPECT_FALSE(base == other);
  other = base;
  other.depth = 11;
  EXPECT_FALSE(base == other);
  EXPECT_FALSE(QosProfile::sensor_data() == QosProfile::default_profile());
  EXPECT_FALSE(QosProfile::latched() == QosProfile::command());
}

TEST(QosStrings, ToStringUsesRos2Spellings) {
  EXPECT_STREQ(to_string(Reliability::kReliable), "reliable");
  EXPECT_STREQ(to_string(Reliability::kBestEffort), "best_effort");
  EXPECT_STREQ(to_string(Durability::kVolatile), "volatile");
  EXPECT_STREQ(to_string(Durability::kTransientLocal), "transient_local");
  EXPECT_STREQ(to_string(History::kKeepLast), "keep_last");
  EXPECT_STREQ(to_string(History::kKeepAll), "keep_all");
}

TEST(QosStrings, ParseAcceptsRos2Spellings) {
  Reliability reliability = Reliability::kReliable;
  ASSERT_TRUE(parse("best_effort", &reliability));
  EXPECT_EQ(reliability, Reliability::kBestEffort);
  ASSERT_TRUE(parse("reliable", &reliability));
  EXPECT_EQ(reliability, Reliability::kReliable);

  Durability durability = Durability::kVolatile;
  ASSERT_TRUE(parse("transient_local", &durability));
  EXPECT_EQ(durability, Durability::kTransientLocal);
  ASSERT_TRUE(parse("volatile", &durability));
  EXPECT_EQ(durability, Durability::kVolatile);

  History history = History::kKeepLast;
  ASSERT_TRUE(parse("keep_all", &history));
  EXPECT_EQ(history, History::kKeepAll);
  ASSERT_TRUE(parse("keep_last", &history));
  EXPECT_EQ(history, History::kKeepLast);
}

TEST(QosStrings, ParseRoundTripsToString) {
  for (const Reliability value : {Reliability::kReliable, Reliability::kBestEffort}) {
    Reliability parsed = value == Reliability::kReliable ? Reliability::kBestEffort
                                                         : Reliability::kReliable;
    ASSERT_TRUE(parse(to_string(value), &parsed)) << to_string(value);
    EXPECT_EQ(parsed, value);
  }
  for (const Durability value : {Durability::kVolatile, Durability::kTransientLocal}) {
    Durability parsed = value == Durability::kVolatile ? Durability::kTransientLocal
                                                       : Durability::kVolatile;
    ASSERT_TRUE(parse(to_string(value), &parsed)) << to_string(value);
    EXPECT_EQ(parsed, value);
  }
  for (const History value : {History::kKeepLast, History::kKeepAll}) {
    History parsed = value == History::kKeepLast ? History::kKeepAll : History::kKeepLast;
    ASSERT_TRUE(parse(to_string(value), &parsed)) << to_string(value);
    EXPECT_EQ(parsed, value);
  }
}

TEST(QosStrings, ParseRejectsOtherTextAndLeavesTheValue) {
  for (const std::string text : {"", "Reliable", "RELIABLE", "best effort", "besteffort",
                                 "reliable ", "transient_local", "keep_last"}) {
    Reliability reliability = Reliability::kReliable;
    EXPECT_FALSE(parse(text, &reliability)) << "'" << text << "'";
    EXPECT_EQ(reliability, Reliability::kReliable) << "'" << text << "' changed the output";
  }
  for (const std::string text : {"", "Volatile", "transient", "persistent", "reliable"}) {
    Durability durability = Durability::kTransientLocal;
    EXPECT_FALSE(parse(text, &durability)) << "'" << text << "'";
    EXPECT_EQ(durability, Durability::kTransientLocal) << "'" << text << "' changed the output";
  }
  for (const std::string text : {"", "keep last", "KEEP_ALL", "last", "volatile"}) {
    History history = History::kKeepAll;
    EXPECT_FALSE(parse(text, &history)) << "'" << text << "'";
    EXPECT_EQ(history, History::kKeepAll) << "'" << text << "' changed the output";
  }
}

TEST(QosStrings, Describe) {
  EXPECT_EQ(describe(QosProfile::latched()), "reliable, transient_local, keep_last 1");
  EXPECT_EQ(describe(QosProfile::sensor_data()), "best_effort, volatile, keep_last 5");
  EXPECT_EQ(describe(QosProfile::default_profile()), "reliable, volatile, keep_last 10");
  QosProfile all = QosProfile::default_profile();
  all.history = History::kKeepAll;
  EXPECT_EQ(describe(all), "reliable, volatile, keep_all");
}

// ---------------------------------------------------------------- Fast DDS mapping

struct Expected {
  QosProfile profile;
  dds::ReliabilityQosPolicyKind reliability;
  dds::DurabilityQosPolicyKind durability;
  dds::HistoryQosPolicyKind history;
  std::int32_t depth;
};

std::vector<Expected> mapping_cases() {
  QosProfile keep_all_transient;
  keep_all_transient.reliability = Reliability::kReliable;
  keep_all_transient.durability = Durability::kTransientLocal;
  keep_all_transient.history = History::kKeepAll;
  keep_all_transient.depth = 7;
  QosProfile best_effort_deep = QosProfile::sensor_data().with_depth(42);
  return {
      {QosProfile::default_profile(), dds::RELIABLE_RELIABILITY_QOS, dds::VOLATILE_DURABILITY_QOS,
       dds::KEEP_LAST_HISTORY_QOS, 10},
      {QosProfile::sensor_data(), dds::BEST_EFFORT_RELIABILITY_QOS, dds::VOLATILE_DURABILITY_QOS,
       dds::KEEP_LAST_HISTORY_QOS, 5},
      {QosProfile::latched(), dds::RELIABLE_RELIABILITY_QOS, dds::TRANSIENT_LOCAL_DURABILITY_QOS,
       dds::KEEP_LAST_HISTORY_QOS, 1},
      {QosProfile::command(), dds::RELIABLE_RELIABILITY_QOS, dds::VOLATILE_DURABILITY_QOS,
       dds::KEEP_LAST_HISTORY_QOS, 1},
      {keep_all_transient, dds::RELIABLE_RELIABILITY_QOS, dds::TRANSIENT_LOCAL_DURABILITY_QOS,
       dds::KEEP_ALL_HISTORY_QOS, 7},
      {best_effort_deep, dds::BEST_EFFORT_RELIABILITY_QOS, dds::VOLATILE_DURABILITY_QOS,
       dds::KEEP_LAST_HISTORY_QOS, 42},
  };
}

TEST(QosMapping, WriterQosHasEachPolicy) {
  for (const auto& expected : mapping_cases()) {
    const dds::DataWriterQos writer = to_writer_qos(expected.profile);
    const std::string what = describe(expected.profile);
    EXPECT_EQ(writer.reliability().kind, expected.reliability) << what;
    EXPECT_EQ(writer.durability().kind, expected.durability) << what;
    EXPECT_EQ(writer.history().kind, expected.history) << what;
    EXPECT_EQ(writer.history().depth, expected.depth) << what;
    EXPECT_EQ(writer.data_sharing().kind(), dds::OFF) << what;
    EXPECT_EQ(writer.endpoint().history_memory_policy,
              eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE)
        << what;
  }
}

TEST(QosMapping, ReaderQosHasEachPolicy) {
  for (const auto& expected : mapping_cases()) {
    const dds::DataReaderQos reader = to_reader_qos(expected.profile);
    const std::string what = describe(expected.profile);
    EXPECT_EQ(reader.reliability().kind, expected.reliability) << what;
    EXPECT_EQ(reader.durability().kind, expected.durability) << what;
    EXPECT_EQ(reader.history().kind, expected.history) << what;
    EXPECT_EQ(reader.history().depth, expected.depth) << what;
    EXPECT_EQ(reader.data_sharing().kind(), dds::OFF) << what;
    EXPECT_EQ(reader.endpoint().history_memory_policy,
              eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE)
        << what;
  }
}

// Fast DDS's own defaults differ from ROS 2's in both directions (writers default to
// transient local, readers to best effort), so the mapping must set every policy.
TEST(QosMapping, OverridesFastDdsDefaults) {
  const dds::DataWriterQos writer = to_writer_qos(QosProfile::default_profile());
  EXPECT_EQ(writer.durability().kind, dds::VOLATILE_DURABILITY_QOS);
  const dds::DataReaderQos reader = to_reader_qos(QosProfile::default_profile());
  EXPECT_EQ(reader.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
  const dds::DataReaderQos best_effort_reader = to_reader_qos(QosProfile::sensor_data());
  EXPECT_EQ(best_effort_reader.reliability().kind, dds::BEST_EFFORT_RELIABILITY_QOS);
  const dds::DataWriterQos latched_writer = to_writer_qos(QosProfile::latched());
  EXPECT_EQ(latched_writer.durability().kind, dds::TRANSIENT_LOCAL_DURABILITY_QOS);
}

TEST(QosMapping, ZeroDepthBecomesOne) {
  // DDS rejects KEEP_LAST with depth 0; the mapping keeps the endpoint creatable.
  EXPECT_EQ(to_writer_qos(QosProfile::default_profile().with_depth(0)).history().depth, 1);
  EXPECT_EQ(to_reader_qos(QosProfile::default_profile().with_depth(0)).history().depth, 1);
}

TEST(QosMapping, WritersPublishSynchronously) {
  EXPECT_EQ(to_writer_qos(QosProfile::default_profile()).publish_mode().kind,
            dds::SYNCHRONOUS_PUBLISH_MODE);
}

}  // namespace
}  // namespace endoscan::core
