// `endoscan record`, `bag info`, `bag recover` and `play` as the user runs them, each in its
// own process, against typed publishers and subscribers in this one, over shared memory and
// over UDP. The recordings are read back by the reference MCAP reader (npm @mcap/core) and
// decoded by @foxglove/rosmsg2-serialization from the schemas in the file: the decoded values
// must be what was published.
#include "child_process.hpp"
#include "endoscan/bag/mcap_writer.hpp"
#include "endoscan/core/node.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

namespace {

using endoscan::core::QosProfile;
using endoscan::core::TransportKind;
using endoscan::test::ChildProcess;
using endoscan::test::wait_until;
using nlohmann::json;

constexpr int kMessagesPerTopic = 5;

struct TransportCase {
  const char* name;  ///< ENDOSCAN_TRANSPORT
  TransportKind kind;
};
void PrintTo(const TransportCase& transport, std::ostream* out) { *out << transport.name; }

std::string temp_dir() {
  std::string dir = std::filesystem::temp_directory_path() / ("endoscan_recording_" + std::to_string(getpid()) + "_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The reference reader's JSON of `file`, or a failure with what it said.
json reference_read(const std::string& file) {
  ChildProcess node({NODE_EXE, std::string(ENDOSCAN_SOURCE_DIR) + "/tests/bag/conformance/read_mcap.mjs", file,
                     "--source", ENDOSCAN_SOURCE_DIR});
  const int code = node.wait(60.0);
  const std::string out = node.output();
  EXPECT_EQ(code, 0) << out;
  const auto start = out.find('{');
  if (code != 0 || start == std::string::npos) return json::object();
  return json::parse(out.substr(start));
}

std::vector<json> messages_on(const json& read, const std::string& topic) {
  std::vector<json> values;
  for (const auto& message : read["messages"]) {
    if (message["topic"] == topic) values.push_back(message);
  }
  return values;
}

class Recording : public ::testing::TestWithParam<TransportCase> {
 protected:
  void SetUp() override {
    domain_ = endoscan::test::random_domain_id();
    dir_ = temp_dir();
    endoscan::core::ContextOptions options;
    options.domain_id = domain_;
    options.participant_name = "recording_test";
    options.transport.kind = GetParam().kind;
    options.transport.localhost_only = true;
    ASSERT_TRUE(endoscan::core::Context::create(options, &context_).is_ok());
    node_ = std::make_unique<endoscan::core::Node>(*context_, "test", endoscan::core::Params());
    node_->start();
  }
  void TearDown() override {
    node_->stop();
    std::filesystem::remove_all(dir_);
  }
  std::map<std::string, std::string> environment() const {
    return {{"ROS_DOMAIN_ID", std::to_string(domain_)}, {"ROS_LOCALHOST_ONLY", "1"},
            {"ENDOSCAN_TRANSPORT", GetParam().name}};
  }
  std::unique_ptr<ChildProcess> endoscan(std::vector<std::string> args) const {
    args.insert(args.begin(), ENDOSCAN_EXE);
    return std::make_unique<ChildProcess>(args, environment());
  }
  int run(std::vector<std::string> args, std::string* output, double timeout_s = 30.0) const {
    auto child = endoscan(std::move(args));
    const int code = child->wait(timeout_s);
    *output = child->output();
    return code;
  }

  int domain_ = 0;
  std::string dir_;
  std::unique_ptr<endoscan::core::Context> context_;
  std::unique_ptr<endoscan::core::Node> node_;
};

geometry_msgs::msg::PoseStamped pose_message(int i) {
  geometry_msgs::msg::PoseStamped pose;
  pose.header().stamp().sec(1000 + i);
  pose.header().stamp().nanosec(static_cast<std::uint32_t>(i * 1000));
  pose.header().frame_id("camera");
  pose.pose().position().x(0.001 * i);
  pose.pose().position().y(-0.25);
  pose.pose().position().z(1e-9 * i);
  pose.pose().orientation().w(1.0);
  return pose;
}

sensor_msgs::msg::Image image_message(int i) {
  sensor_msgs::msg::Image image;
  image.header().frame_id("pcle");
  image.height(3);
  image.width(4);
  image.encoding("mono8");
  image.step(4);
  std::vector<std::uint8_t> data(12);
  for (std::size_t b = 0; b < data.size(); ++b) data[b] = static_cast<std::uint8_t>(i * 20 + static_cast<int>(b));
  image.data(data);
  return image;
}

endoscan_msgs::msg::MosaicShift shift_message(int i) {
  endoscan_msgs::msg::MosaicShift shift;
  shift.region_id("region_" + std::to_string(i));
  shift.frame_sequence(static_cast<std::uint64_t>(1) << 40U | static_cast<std::uint64_t>(i));
  shift.x_um(12.5 * i);
  shift.valid(i % 2 == 0);
  return shift;
}

TEST_P(Recording, TheReferenceReaderDecodesWhatWasPublished) {
  auto poses = node_->create_publisher<geometry_msgs::msg::PoseStamped>("/t/pose", QosProfile::default_profile());
  auto images = node_->create_publisher<sensor_msgs::msg::Image>("/t/image", QosProfile::sensor_data());
  auto shifts = node_->create_publisher<endoscan_msgs::msg::MosaicShift>("/t/shift", QosProfile::default_profile());
  auto joints = node_->create_publisher<sensor_msgs::msg::JointState>("/t/joints", QosProfile::default_profile());
  auto state = node_->create_publisher<crtk_msgs::msg::OperatingState>("/t/state", QosProfile::latched());
  crtk_msgs::msg::OperatingState latched;
  latched.state("ENABLED");
  latched.is_homed(true);
  state->publish(latched);  // before the recorder starts: it must arrive as a latched sample

  const std::string file = dir_ + "/typed.mcap";
  auto recorder = endoscan({"record", "/t/pose", "/t/image", "/t/shift", "/t/joints", "/t/state", "-o", file,
                            "--compression", GetParam().kind == TransportKind::kUdp ? "lz4" : "zstd"});
  ASSERT_TRUE(wait_until([&] {
    return poses->matched_count() > 0 && images->matched_count() > 0 && shifts->matched_count() > 0 &&
           joints->matched_count() > 0 && state->matched_count() > 0;
  }, 20.0)) << recorder->output();
  for (int i = 0; i < kMessagesPerTopic; ++i) {
    poses->publish(pose_message(i));
    images->publish(image_message(i));
    shifts->publish(shift_message(i));
    sensor_msgs::msg::JointState joint;
    joint.name({"outer_yaw", "outer_pitch"});
    joint.position({0.1 * i, -0.2 * i});
    joints->publish(joint);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // best effort: no burst
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  recorder->signal(SIGINT);
  ASSERT_EQ(recorder->wait(20.0), 0) << recorder->output();

  const json read = reference_read(file);
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(read["profile"], "ros2");
  EXPECT_EQ(read["statistics"]["messageCount"], std::to_string(4 * kMessagesPerTopic + 1));
  EXPECT_GE(read["chunkIndexes"].get<int>(), 1);
  std::map<std::string, json> channels;
  for (const auto& channel : read["channels"]) channels[channel["topic"]] = channel;
  ASSERT_EQ(channels.size(), 5U);
  EXPECT_EQ(channels["/t/pose"]["schemaName"], "geometry_msgs/msg/PoseStamped");
  EXPECT_EQ(channels["/t/pose"]["schemaEncoding"], "ros2msg");
  EXPECT_EQ(channels["/t/pose"]["messageEncoding"], "cdr");
  const std::string image_qos = channels["/t/image"]["metadata"]["offered_qos_profiles"];
  EXPECT_NE(image_qos.find("reliability: best_effort"), std::string::npos) << image_qos;
  const std::string state_qos = channels["/t/state"]["metadata"]["offered_qos_profiles"];
  EXPECT_NE(state_qos.find("durability: transient_local"), std::string::npos) << state_qos;

  const auto pose_values = messages_on(read, "/t/pose");
  ASSERT_EQ(pose_values.size(), static_cast<std::size_t>(kMessagesPerTopic));
  for (int i = 0; i < kMessagesPerTopic; ++i) {
    const json& value = pose_values[i]["value"];
    EXPECT_EQ(value["header"]["stamp"]["sec"], 1000 + i);
    EXPECT_EQ(value["header"]["stamp"]["nanosec"], i * 1000);
    EXPECT_EQ(value["header"]["frame_id"], "camera");
    EXPECT_EQ(value["pose"]["position"]["x"].get<double>(), 0.001 * i);
    EXPECT_EQ(value["pose"]["position"]["z"].get<double>(), 1e-9 * i);
    EXPECT_EQ(value["pose"]["orientation"]["w"].get<double>(), 1.0);
    // Log time = reception, publish time = the writer's source time, which comes first.
    EXPECT_LE(std::stoull(pose_values[i]["publishTime"].get<std::string>()),
              std::stoull(pose_values[i]["logTime"].get<std::string>()));
  }
  const auto image_values = messages_on(read, "/t/image");
  ASSERT_EQ(image_values.size(), static_cast<std::size_t>(kMessagesPerTopic));
  for (int i = 0; i < kMessagesPerTopic; ++i) {
    const std::vector<int> data = image_values[i]["value"]["data"];
    ASSERT_EQ(data.size(), 12U);
    EXPECT_EQ(data[11], i * 20 + 11);
    EXPECT_EQ(image_values[i]["value"]["encoding"], "mono8");
  }
  const auto shift_values = messages_on(read, "/t/shift");
  ASSERT_EQ(shift_values.size(), static_cast<std::size_t>(kMessagesPerTopic));
  for (int i = 0; i < kMessagesPerTopic; ++i) {
    const json& value = shift_values[i]["value"];
    EXPECT_EQ(value["region_id"], "region_" + std::to_string(i));
    EXPECT_EQ(value["frame_sequence"], std::to_string((1ULL << 40U) | static_cast<unsigned>(i)));  // uint64: a bigint
    EXPECT_EQ(value["x_um"].get<double>(), 12.5 * i);
    EXPECT_EQ(value["valid"], i % 2 == 0);
  }
  const auto joint_values = messages_on(read, "/t/joints");
  ASSERT_EQ(joint_values.size(), static_cast<std::size_t>(kMessagesPerTopic));
  EXPECT_EQ(joint_values[3]["value"]["name"], json({"outer_yaw", "outer_pitch"}));
  EXPECT_EQ(joint_values[3]["value"]["position"][1].get<double>(), -0.2 * 3);
  const auto state_values = messages_on(read, "/t/state");
  ASSERT_EQ(state_values.size(), 1U);
  EXPECT_EQ(state_values[0]["value"]["state"], "ENABLED");
  EXPECT_EQ(state_values[0]["value"]["is_homed"], true);

  std::string info;
  ASSERT_EQ(run({"bag", "info", file}, &info), 0) << info;
  EXPECT_NE(info.find("Topic: /t/shift | Type: endoscan_msgs/msg/MosaicShift | Count: 5"), std::string::npos) << info;
}

TEST_P(Recording, AKilledRecorderLosesAtMostItsLastChunkAndRecoverMakesAWholeFile) {
  const std::string params = dir_ + "/recorder.yaml";
  std::ofstream(params) << "recorder:\n  ros__parameters:\n    chunk_max_duration_s: 0.2\n";
  auto chatter = node_->create_publisher<std_msgs::msg::String>("/t/chatter", QosProfile::default_profile().with_depth(100));
  const std::string file = dir_ + "/killed.mcap";
  auto recorder = endoscan({"record", "/t/chatter", "-o", file, "--params", params});
  ASSERT_TRUE(wait_until([&] { return chatter->matched_count() > 0; }, 20.0)) << recorder->output();
  constexpr int kRateHz = 100;
  constexpr int kCount = 150;
  for (int i = 0; i < kCount; ++i) {
    std_msgs::msg::String message;
    message.data("message " + std::to_string(i));
    chatter->publish(message);
    std::this_thread::sleep_for(std::chrono::milliseconds(1000 / kRateHz));
  }
  recorder->signal(SIGKILL);
  recorder->wait(10.0);

  std::string info;
  EXPECT_EQ(run({"bag", "info", file}, &info), 1) << "a cut-off file is reported as such: " << info;
  EXPECT_NE(info.find("endoscan bag recover"), std::string::npos) << info;
  const std::string fixed = dir_ + "/fixed.mcap";
  std::string recover;
  ASSERT_EQ(run({"bag", "recover", file, "-o", fixed}, &recover), 0) << recover;
  const json read = reference_read(fixed);
  ASSERT_FALSE(read.empty());
  const auto values = messages_on(read, "/t/chatter");
  std::printf("[recording] killed after %d messages at %d Hz: %zu recovered\n", kCount, kRateHz, values.size());
  // At most the chunk in memory is lost: 0.2 s of messages, plus the writes in flight.
  EXPECT_GE(static_cast<int>(values.size()), kCount - kRateHz / 5 - 10) << recover;
  for (std::size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(values[i]["value"]["data"], "message " + std::to_string(i)) << "the messages kept are the first ones, in order";
  }
  EXPECT_EQ(run({"bag", "info", fixed}, &info), 0) << info;
}

TEST_P(Recording, PlayRepublishesTheRecordedBytesWithTheirTimingAndDrivesTheClock) {
  auto chatter = node_->create_publisher<std_msgs::msg::String>("/t/chatter", QosProfile::default_profile().with_depth(100));
  auto other = node_->create_publisher<std_msgs::msg::String>("/t/other", QosProfile::default_profile());
  const std::string file = dir_ + "/play.mcap";
  auto recorder = endoscan({"record", "/t/chatter", "/t/other", "-o", file});
  ASSERT_TRUE(wait_until([&] { return chatter->matched_count() > 0 && other->matched_count() > 0; }, 20.0));
  constexpr int kCount = 40;  // 25 Hz for 1.6 s
  for (int i = 0; i < kCount; ++i) {
    std_msgs::msg::String message;
    message.data("n" + std::to_string(i));
    chatter->publish(message);
    other->publish(message);
    std::this_thread::sleep_for(std::chrono::milliseconds(40));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  recorder->signal(SIGINT);
  ASSERT_EQ(recorder->wait(20.0), 0) << recorder->output();

  std::mutex mutex;
  std::vector<std::string> heard;
  std::vector<std::int64_t> heard_at_ns;
  std::atomic<int> other_heard{0};
  std::atomic<std::int64_t> clock_ns{0};
  auto sub = node_->create_subscription<std_msgs::msg::String>(
      "/t/chatter", QosProfile::default_profile().with_depth(100), [&](const std_msgs::msg::String& m) {
        std::lock_guard<std::mutex> lock(mutex);
        heard.push_back(m.data());
        heard_at_ns.push_back(endoscan::core::steady_ns());
      });
  auto other_sub = node_->create_subscription<std_msgs::msg::String>(
      "/t/other", QosProfile::default_profile(), [&](const std_msgs::msg::String&) { ++other_heard; });
  auto clock_sub = node_->create_subscription<rosgraph_msgs::msg::Clock>(
      "/clock", QosProfile::sensor_data(), [&](const rosgraph_msgs::msg::Clock& m) {
        clock_ns = endoscan::core::from_time_msg(m.clock());
      });
  std::string output;
  // --delay: discovery over UDP under ASan can take longer than the default second to match.
  ASSERT_EQ(run({"play", file, "--rate", "2", "--topics", "/t/chatter", "--delay", "3"}, &output, 40.0), 0) << output;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_EQ(heard.size(), static_cast<std::size_t>(kCount)) << output;
  for (int i = 0; i < kCount; ++i) EXPECT_EQ(heard[i], "n" + std::to_string(i));
  EXPECT_EQ(other_heard.load(), 0) << "--topics leaves /t/other out";
  // 39 gaps of 40 ms at rate 2: 0.78 s. Loose bounds: the machine is shared.
  const double span_s = static_cast<double>(heard_at_ns.back() - heard_at_ns.front()) / 1e9;
  EXPECT_GT(span_s, 0.6);
  EXPECT_LT(span_s, 1.3);
  EXPECT_GT(clock_ns.load(), 1'700'000'000'000'000'000LL) << "/clock follows the recording's (wall) times";
}

TEST_P(Recording, BadInputGivesAClearMessageAndANonZeroExit) {
  std::string output;
  const std::string text = dir_ + "/notes.txt";
  std::ofstream(text) << "not a recording";
  EXPECT_EQ(run({"bag", "info", text}, &output), 2);
  EXPECT_NE(output.find("is not an MCAP file"), std::string::npos) << output;
  EXPECT_EQ(run({"play", text}, &output), 2);
  EXPECT_NE(output.find("is not an MCAP file"), std::string::npos) << output;

  // A file of a type nobody can decode (a schema in another encoding) is refused before
  // anything is published.
  const std::string foreign = dir_ + "/foreign.mcap";
  {
    endoscan::bag::McapWriter writer;
    ASSERT_TRUE(writer.open(foreign).is_ok());
    std::uint16_t schema = 0;
    std::uint16_t channel = 0;
    ASSERT_TRUE(writer.add_schema("acme.Telemetry", "protobuf", "\x0a\x05", &schema).is_ok());
    ASSERT_TRUE(writer.add_channel(schema, "/acme", "protobuf", {}, &channel).is_ok());
    const std::uint8_t bytes[3] = {1, 2, 3};
    ASSERT_TRUE(writer.write(channel, 1, 1, bytes, 3).is_ok());
    ASSERT_TRUE(writer.close().is_ok());
  }
  EXPECT_EQ(run({"play", foreign}, &output), 2);
  EXPECT_NE(output.find("/acme: message encoding 'protobuf'"), std::string::npos) << output;

  // A topic nobody publishes: the recording still closes, and the exit names the topic.
  const std::string empty = dir_ + "/empty.mcap";
  EXPECT_EQ(run({"record", "/t/nobody", "-o", empty, "--duration", "1.5"}, &output), 1);
  EXPECT_NE(output.find("no publisher of /t/nobody"), std::string::npos) << output;

  // A full disk: the recorder says so and what to do.
  auto chatter = node_->create_publisher<std_msgs::msg::String>("/t/chatter", QosProfile::default_profile());
  EXPECT_NE(run({"record", "/t/chatter", "-o", "/dev/full", "--duration", "1"}, &output), 0);
  EXPECT_NE(output.find("No space left on device"), std::string::npos) << output;
}

INSTANTIATE_TEST_SUITE_P(Transports, Recording,
                         ::testing::Values(TransportCase{"shm", TransportKind::kShm},
                                           TransportCase{"udp", TransportKind::kUdp}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
