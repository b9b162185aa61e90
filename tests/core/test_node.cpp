// Tests for the node layer on real Fast DDS, in this process, on localhost only: the shared
// Context (one DomainParticipant), typed and raw publishers and subscriptions, callbacks on
// the node's executor thread, QoS presets and qos_overrides, latching, /clock, remapping.
//
// Every test uses its own domain id in [100, 200] so concurrent test processes do not meet.

#include "endoscan/core/context.hpp"
#include "endoscan/core/names.hpp"
#include "endoscan/core/node.hpp"
#include "endoscan/core/params.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include "child_process.hpp"
#include "pose_checks.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace endoscan::core {
namespace {

using namespace std::chrono_literals;
using geometry_msgs::msg::PoseStamped;

using endoscan::test::wait_until;

int test_domain_id() {
  static std::atomic<unsigned> counter{0};
  const unsigned seed = static_cast<unsigned>(::getpid()) * 7U + counter++;
  return 100 + static_cast<int>(seed % 101U);
}

ContextOptions test_options(int domain_id) {
  ContextOptions options;
  options.domain_id = domain_id;
  options.participant_name = "core_tests";
  options.transport.localhost_only = true;
  return options;
}

Params params_for(const std::string& node,
                  const std::vector<std::pair<std::string, std::string>>& values = {}) {
  Params params(node, {});
  for (const auto& [key, value] : values) params.set(key, value, "test");
  return params;
}

PoseStamped sample_pose(int seq = 0) {
  PoseStamped pose;
  pose.header().stamp().sec(1'700'000'000 + seq);
  pose.header().stamp().nanosec(123'456'789U);
  pose.header().frame_id("PSM1_base");
  pose.pose().position().x(0.125 + seq);
  pose.pose().position().y(-2.5e-3);
  pose.pose().position().z(1e-9);
  pose.pose().orientation().x(0.1);
  pose.pose().orientation().y(-0.2);
  pose.pose().orientation().z(0.3);
  pose.pose().orientation().w(0.927);
  return pose;
}

using endoscan::test::expect_same_pose;

// The exact bytes the generated type puts on the wire for `message`.
template <class T>
std::vector<std::uint8_t> cdr_of(const T& message) {
  typename msgs::MsgTraits<T>::PubSubType type;
  T copy = message;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  EXPECT_TRUE(type.serialize(&copy, &payload));
  return {payload.data, payload.data + payload.length};
}

// The id of `node`'s executor thread, learnt from a posted job.
std::thread::id executor_thread_of(Node& node) {
  std::mutex mutex;
  std::optional<std::thread::id> id;
  node.executor().post([&] {
    std::lock_guard<std::mutex> lock(mutex);
    id = std::this_thread::get_id();
  });
  const bool ran = wait_until([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return id.has_value();
  });
  EXPECT_TRUE(ran) << "the node's executor did not run a posted job (not started?)";
  std::lock_guard<std::mutex> lock(mutex);
  return id.value_or(std::thread::id());
}

// What a subscription callback saw, guarded for the test thread.
template <class T>
struct Inbox {
  std::mutex mutex;
  std::vector<T> messages;
  std::vector<std::thread::id> threads;
  std::vector<bool> in_executor;
  std::vector<MessageInfo> infos;

  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return messages.size();
  }
  void add(const T& message, const MessageInfo& info, bool on_executor) {
    std::lock_guard<std::mutex> lock(mutex);
    messages.push_back(message);
    threads.push_back(std::this_thread::get_id());
    in_executor.push_back(on_executor);
    infos.push_back(info);
  }
};

// The RTPS participant id Fast DDS gave this context's participant (bytes 8-11 of the GUID
// prefix, little endian); it picks the participant's unicast discovery ports.
std::uint32_t participant_number(const Context& context) {
  const auto& prefix = context.participant()->guid().guidPrefix.value;
  return static_cast<std::uint32_t>(prefix[8]) | (static_cast<std::uint32_t>(prefix[9]) << 8U) |
         (static_cast<std::uint32_t>(prefix[10]) << 16U) |
         (static_cast<std::uint32_t>(prefix[11]) << 24U);
}

class NodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_id_ = test_domain_id();
    const Status status = Context::create(test_options(domain_id_), &context_);
    ASSERT_TRUE(status) << status.message();
    ASSERT_NE(context_, nullptr);
  }

  int domain_id_ = 0;
  std::unique_ptr<Context> context_;
};

// ---------------------------------------------------------------- context

TEST_F(NodeTest, ContextUsesTheDomainId) {
  ASSERT_NE(context_->participant(), nullptr);
  EXPECT_EQ(static_cast<int>(context_->participant()->get_domain_id()), domain_id_);
  EXPECT_NE(context_->publisher(), nullptr);
  EXPECT_NE(context_->subscriber(), nullptr);
}

TEST_F(NodeTest, NodesShareTheContextsParticipant) {
  Node a(*context_, "a", params_for("a"));
  Node b(*context_, "b", params_for("b"));
  EXPECT_EQ(&a.context(), &b.context());
  EXPECT_EQ(a.context().participant(), b.context().participant());
  EXPECT_EQ(a.context().participant(), context_->participant());
  // One participant on this domain in this process.
  auto* found = eprosima::fastdds::dds::DomainParticipantFactory::get_instance()
                    ->lookup_participant(static_cast<eprosima::fastdds::dds::DomainId_t>(domain_id_));
  EXPECT_EQ(found, context_->participant());
}

// Restores one environment variable at scope exit.
class EnvGuard {
 public:
  explicit EnvGuard(const char* name) : name_(name) {
    if (const char* value = std::getenv(name)) old_ = value;
  }
  ~EnvGuard() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }
  EnvGuard(const EnvGuard&) = delete;
  EnvGuard& operator=(const EnvGuard&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(ContextOptions, DomainComesFromRosDomainId) {
  EnvGuard guard("ROS_DOMAIN_ID");
  ::unsetenv("ROS_DOMAIN_ID");
  ContextOptions unset;
  ASSERT_TRUE(ContextOptions::from_environment(&unset));
  EXPECT_EQ(unset.domain_id, 0) << "default domain is 0";

  ::setenv("ROS_DOMAIN_ID", "42", 1);
  ContextOptions set;
  ASSERT_TRUE(ContextOptions::from_environment(&set));
  EXPECT_EQ(set.domain_id, 42);

  ::setenv("ROS_DOMAIN_ID", "", 1);  // empty means unset, as in ROS 2
  ContextOptions empty;
  ASSERT_TRUE(ContextOptions::from_environment(&empty));
  EXPECT_EQ(empty.domain_id, 0);

  for (const char* bad : {"abc", "4x", "-1", "233", "99999"}) {
    ::setenv("ROS_DOMAIN_ID", bad, 1);
    ContextOptions options;
    const Status status = ContextOptions::from_environment(&options);
    EXPECT_FALSE(status) << "ROS_DOMAIN_ID=" << bad << " was accepted";
    EXPECT_NE(status.message().find("ROS_DOMAIN_ID"), std::string::npos) << status.message();
    EXPECT_NE(status.message().find(bad), std::string::npos) << status.message();
  }
}

TEST(ContextOptions, LocalhostOnlyFromEnvironment) {
  EnvGuard range("ROS_AUTOMATIC_DISCOVERY_RANGE");
  EnvGuard localhost("ROS_LOCALHOST_ONLY");
  ::unsetenv("ROS_AUTOMATIC_DISCOVERY_RANGE");
  ::setenv("ROS_LOCALHOST_ONLY", "1", 1);
  ContextOptions options;
  ASSERT_TRUE(ContextOptions::from_environment(&options));
  EXPECT_TRUE(options.transport.localhost_only);
  ::unsetenv("ROS_LOCALHOST_ONLY");
  ::setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST", 1);
  ContextOptions by_range;
  ASSERT_TRUE(ContextOptions::from_environment(&by_range));
  EXPECT_TRUE(by_range.transport.localhost_only);
  ::setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET", 1);
  ContextOptions subnet;
  ASSERT_TRUE(ContextOptions::from_environment(&subnet));
  EXPECT_FALSE(subnet.transport.localhost_only);
}

// ---------------------------------------------------------------- typed pub/sub

TEST_F(NodeTest, TypedPoseStampedArrivesWithEveryFieldOnTheSubscribersExecutor) {
  Inbox<PoseStamped> inbox;
  Node talker(*context_, "talker", params_for("talker"));
  Node listener(*context_, "listener", params_for("listener"));
  Node* listener_ptr = &listener;
  auto sub = listener.create_subscription<PoseStamped>(
      "/PSM1/measured_cp", QosProfile::default_profile(),
      [&inbox, listener_ptr](const PoseStamped& msg, const MessageInfo& info) {
        inbox.add(msg, info, listener_ptr->executor().in_executor_thread());
      });
  auto pub = talker.create_publisher<PoseStamped>("/PSM1/measured_cp",
                                                  QosProfile::default_profile());
  EXPECT_EQ(pub->topic(), "/PSM1/measured_cp");
  ASSERT_TRUE(wait_until([&] { return pub->matched_count() == 1 && sub->matched_count() == 1; }))
      << "pub matched " << pub->matched_count() << ", sub matched " << sub->matched_count();

  // Nothing is delivered before the node starts (no callback during construction).
  ASSERT_TRUE(pub->publish(sample_pose(0)));
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(inbox.size(), 0U) << "a callback ran before Node::start()";

  // A timer of the listener learns its executor thread too.
  std::mutex timer_mutex;
  std::optional<std::thread::id> timer_thread;
  listener.start();
  talker.start();
  auto timer = listener.create_timer(0.005, [&] {
    std::lock_guard<std::mutex> lock(timer_mutex);
    timer_thread = std::this_thread::get_id();
  });
  const std::thread::id listener_thread = executor_thread_of(listener);
  const std::thread::id talker_thread = executor_thread_of(talker);
  ASSERT_TRUE(wait_until([&] { return inbox.size() >= 1; })) << "first sample never arrived";

  constexpr int kCount = 10;
  for (int i = 1; i <= kCount; ++i) ASSERT_TRUE(pub->publish(sample_pose(i)));
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lock(inbox.mutex);
    return !inbox.messages.empty() &&
           inbox.messages.back().header().stamp().sec() == sample_pose(kCount).header().stamp().sec();
  })) << "the last sample never arrived";
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lock(timer_mutex);
    return timer_thread.has_value();
  }));
  timer->cancel();

  std::lock_guard<std::mutex> lock(inbox.mutex);
  expect_same_pose(inbox.messages.front(), sample_pose(0));
  expect_same_pose(inbox.messages.back(), sample_pose(kCount));
  for (std::size_t i = 1; i < inbox.messages.size(); ++i) {
    EXPECT_LT(inbox.messages[i - 1].header().stamp().sec(), inbox.messages[i].header().stamp().sec())
        << "samples out of order";
  }
  {
    std::lock_guard<std::mutex> timer_lock(timer_mutex);
    EXPECT_EQ(*timer_thread, listener_thread);
  }
  EXPECT_NE(listener_thread, talker_thread) << "each node has its own executor thread";
  for (std::size_t i = 0; i < inbox.threads.size(); ++i) {
    EXPECT_EQ(inbox.threads[i], listener_thread)
        << "callback " << i << " ran off the listener's executor thread";
    EXPECT_NE(inbox.threads[i], std::this_thread::get_id()) << "callback ran on the test thread";
    EXPECT_TRUE(inbox.in_executor[i]);
    EXPECT_GT(inbox.infos[i].source_timestamp_ns, 0);
    EXPECT_GT(inbox.infos[i].reception_timestamp_ns, 0);
  }
}

TEST_F(NodeTest, TwoContextsOnOneDomainTalkOverTheTransport) {
  // Two processes' worth of participants, in one process: discovery and data cross the
  // (localhost-only) transports rather than Fast DDS's intra-participant shortcut.
  std::unique_ptr<Context> other;
  const Status status = Context::create(test_options(domain_id_), &other);
  ASSERT_TRUE(status) << status.message();
  // Fast DDS 2.9 numbers participants 0, 1, 2, ... for the life of a process and never reuses
  // a number; localhost-only discovery probes the unicast ports of numbers 0-31 only. Under
  // ctest every test is a fresh process; after 32 participants in one process (gtest_repeat)
  // these two could not find each other, which says nothing about this code.
  if (participant_number(*context_) >= 32 || participant_number(*other) >= 32) {
    GTEST_SKIP() << "participant numbers " << participant_number(*context_) << ", "
                 << participant_number(*other) << " are past Fast DDS's initial-peers range";
  }
  Inbox<PoseStamped> inbox;
  {
    Node talker(*context_, "talker", params_for("talker"));
    Node listener(*other, "listener", params_for("listener"));
    auto sub = listener.create_subscription<PoseStamped>(
        "/probe/pose", QosProfile::default_profile(),
        [&inbox](const PoseStamped& msg, const MessageInfo& info) { inbox.add(msg, info, true); });
    auto pub = talker.create_publisher<PoseStamped>("/probe/pose", QosProfile::default_profile());
    listener.start();
    talker.start();
    ASSERT_TRUE(wait_until([&] { return pub->matched_count() == 1 && sub->matched_count() == 1; },
                           10000ms))
        << "participants on domain " << domain_id_ << " did not discover each other";
    ASSERT_TRUE(pub->publish(sample_pose(7)));
    ASSERT_TRUE(wait_until([&] { return inbox.size() >= 1; }));
  }
  std::lock_guard<std::mutex> lock(inbox.mutex);
  expect_same_pose(inbox.messages.front(), sample_pose(7));
}

// ---------------------------------------------------------------- QoS

TEST_F(NodeTest, BestEffortPublisherDoesNotMatchAReliableSubscriptionUntilOverridden) {
  Inbox<PoseStamped> strict_inbox;
  Inbox<PoseStamped> relaxed_inbox;
  Node talker(*context_, "talker", params_for("talker"));
  Node strict(*context_, "strict", params_for("strict"));
  Node relaxed(*context_, "relaxed",
               params_for("relaxed", {{"qos_overrides./camera_pose.subscription.reliability",
                                       "best_effort"}}));
  auto pub = talker.create_publisher<PoseStamped>("/camera_pose", QosProfile::sensor_data());
  auto strict_sub = strict.create_subscription<PoseStamped>(
      "/camera_pose", QosProfile::default_profile(),
      [&](const PoseStamped& msg, const MessageInfo& info) { strict_inbox.add(msg, info, true); });
  // Same preset in code as `strict`; the parameter makes it best effort.
  auto relaxed_sub = relaxed.create_subscription<PoseStamped>(
      "/camera_pose", QosProfile::default_profile(),
      [&](const PoseStamped& msg, const MessageInfo& info) { relaxed_inbox.add(msg, info, true); });
  EXPECT_NO_THROW(relaxed.params().check_all_declared())
      << "the qos_overrides key must count as declared";
  strict.start();
  relaxed.start();

  ASSERT_TRUE(wait_until([&] { return relaxed_sub->matched_count() == 1; }))
      << "the overridden (best effort) subscription never matched";
  // Discovery of all three endpoints is local to one participant: by now the reliable one
  // would have matched if it were going to.
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(strict_sub->matched_count(), 0) << "best effort writer matched a reliable reader";
  EXPECT_EQ(pub->matched_count(), 1);

  // Best effort: publish until one arrives.
  ASSERT_TRUE(wait_until([&] {
    pub->publish(sample_pose(1));
    return relaxed_inbox.size() >= 1;
  }));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(strict_inbox.size(), 0U);
}

TEST_F(NodeTest, QosOverridesFromAParameterFile) {
  const std::string path = ::testing::TempDir() + "endoscan_qos_" + std::to_string(::getpid()) +
                           ".yaml";
  {
    FILE* file = std::fopen(path.c_str(), "w");
    ASSERT_NE(file, nullptr);
    std::fputs(
        "talker:\n"
        "  ros__parameters:\n"
        "    qos_overrides:\n"
        "      /scan/status:\n"
        "        publisher:\n"
        "          reliability: best_effort\n"
        "          durability: transient_local\n"
        "          history: keep_last\n"
        "          depth: 3\n",
        file);
    std::fclose(file);
  }
  Params params = ParameterFiles::load({path}).for_node("talker");
  std::remove(path.c_str());
  Node talker(*context_, "talker", std::move(params));
  auto pub = talker.create_publisher<PoseStamped>("/scan/status", QosProfile::default_profile());
  EXPECT_EQ(pub->qos().reliability, Reliability::kBestEffort);
  EXPECT_EQ(pub->qos().durability, Durability::kTransientLocal);
  EXPECT_EQ(pub->qos().history, History::kKeepLast);
  EXPECT_EQ(pub->qos().depth, 3U);
  EXPECT_NO_THROW(talker.params().check_all_declared());
  // Another topic keeps its preset.
  auto other = talker.create_publisher<PoseStamped>("/scan/other", QosProfile::latched());
  EXPECT_TRUE(other->qos() == QosProfile::latched());
}

TEST_F(NodeTest, QosOverrideForAnUnusedTopicIsAnUnknownParameter) {
  Node talker(*context_, "talker",
              params_for("talker", {{"qos_overrides./typo.publisher.depth", "3"}}));
  auto pub = talker.create_publisher<PoseStamped>("/topic", QosProfile::default_profile());
  try {
    talker.params().check_all_declared();
    ADD_FAILURE() << "an override for a topic nobody uses was accepted";
  } catch (const ParameterError& error) {
    EXPECT_NE(std::string(error.what()).find("qos_overrides./typo.publisher.depth"),
              std::string::npos)
        << error.what();
  }
}

TEST_F(NodeTest, BadQosOverrideValueNamesTheKey) {
  Node talker(*context_, "talker",
              params_for("talker", {{"qos_overrides./topic.publisher.reliability", "sometimes"},
                                    {"qos_overrides./depth.publisher.depth", "0"}}));
  try {
    talker.create_publisher<PoseStamped>("/topic", QosProfile::default_profile());
    ADD_FAILURE() << "reliability 'sometimes' was accepted";
  } catch (const ParameterError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("qos_overrides./topic.publisher.reliability"), std::string::npos)
        << message;
    EXPECT_NE(message.find("sometimes"), std::string::npos) << message;
  }
  EXPECT_THROW(talker.create_publisher<PoseStamped>("/depth", QosProfile::default_profile()),
               ParameterError);
}

/// Blocks `node`'s executor with one job until release() (or destruction): samples published
/// meanwhile wait in the readers, as behind a callback that stalls.
class ExecutorStall {
 public:
  explicit ExecutorStall(Node& node) {
    node.executor().post([released = released_] {
      while (!released->load()) std::this_thread::sleep_for(1ms);
    });
  }
  ~ExecutorStall() { release(); }
  ExecutorStall(const ExecutorStall&) = delete;
  ExecutorStall& operator=(const ExecutorStall&) = delete;
  void release() { released_->store(true); }

 private:
  std::shared_ptr<std::atomic<bool>> released_ = std::make_shared<std::atomic<bool>>(false);
};

template <class... Endpoints>
bool all_matched(const Endpoints&... endpoints) {
  return wait_until([&] { return ((endpoints->matched_count() == 1) && ...); });
}

// A component stalled in one callback finds both topics' backlogs waiting; taking one sample
// per job lets them interleave (taking a topic's whole backlog at once put every image ahead
// of the poses that arrived beside them, and the mosaicker extrapolated stale poses).
TEST_F(NodeTest, BacklogsOfTwoTopicsInterleaveAfterAStall) {
  Node talker(*context_, "talker", params_for("talker"));
  Node listener(*context_, "listener", params_for("listener"));
  std::mutex order_mutex;
  std::string order;  // one letter per delivered sample, in delivery order
  const auto record = [&](char topic) {
    std::lock_guard<std::mutex> lock(order_mutex);
    order.push_back(topic);
  };
  const QosProfile deep = QosProfile::default_profile().with_depth(50);
  auto images = listener.create_subscription<PoseStamped>(
      "/images", deep, [&](const PoseStamped&, const MessageInfo&) { record('i'); });
  auto poses = listener.create_subscription<PoseStamped>(
      "/poses", deep, [&](const PoseStamped&, const MessageInfo&) { record('p'); });
  auto image_pub = talker.create_publisher<PoseStamped>("/images", deep);
  auto pose_pub = talker.create_publisher<PoseStamped>("/poses", deep);
  ASSERT_TRUE(all_matched(images, poses, image_pub, pose_pub));
  listener.start();
  talker.start();
  ExecutorStall stall(listener);
  constexpr int kEach = 20;
  for (int i = 0; i < kEach; ++i) ASSERT_TRUE(image_pub->publish(sample_pose(i)));
  for (int i = 0; i < kEach; ++i) ASSERT_TRUE(pose_pub->publish(sample_pose(i)));
  std::this_thread::sleep_for(500ms);  // both backlogs reach the readers while the stall lasts
  stall.release();
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lock(order_mutex);
    return order.size() == static_cast<std::size_t>(2 * kEach);
  })) << "not every sample was delivered";
  std::lock_guard<std::mutex> lock(order_mutex);
  const std::string first_ten = order.substr(0, 10);
  EXPECT_GE(std::count(first_ten.begin(), first_ten.end(), 'p'), 4)
      << "delivery order " << order << ": one topic's backlog went first";
}

// A callback that needs another topic's newest samples takes them first: after a stall, the
// image callback sees every pose published before the image, not only the first of the backlog.
TEST_F(NodeTest, ACallbackCanTakeAnotherTopicsPendingSamplesFirst) {
  Node talker(*context_, "talker", params_for("talker"));
  Node listener(*context_, "listener", params_for("listener"));
  const QosProfile deep = QosProfile::default_profile().with_depth(50);
  std::atomic<int> poses_seen{0};
  std::atomic<int> poses_at_image{-1};
  std::shared_ptr<Subscription<PoseStamped>> poses = listener.create_subscription<PoseStamped>(
      "/poses", deep, [&](const PoseStamped&, const MessageInfo&) { ++poses_seen; });
  auto images = listener.create_subscription<PoseStamped>("/images", deep, [&](const PoseStamped&, const MessageInfo&) {
    poses->deliver_pending();
    poses_at_image.store(poses_seen.load());
  });
  auto pose_pub = talker.create_publisher<PoseStamped>("/poses", deep);
  auto image_pub = talker.create_publisher<PoseStamped>("/images", deep);
  ASSERT_TRUE(all_matched(images, poses, image_pub, pose_pub));
  listener.start();
  talker.start();
  ExecutorStall stall(listener);
  constexpr int kPoses = 5;
  for (int i = 0; i < kPoses; ++i) ASSERT_TRUE(pose_pub->publish(sample_pose(i)));
  ASSERT_TRUE(image_pub->publish(sample_pose(0)));
  std::this_thread::sleep_for(500ms);  // all reach the readers while the stall lasts
  stall.release();
  ASSERT_TRUE(wait_until([&] { return poses_at_image.load() >= 0; })) << "the image was not delivered";
  EXPECT_EQ(poses_at_image.load(), kPoses);
  ASSERT_TRUE(wait_until([&] { return poses_seen.load() == kPoses; }));
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(poses_seen.load(), kPoses) << "a pose was delivered twice";
}

TEST_F(NodeTest, LatchedPublisherDeliversTheLastSampleToALateSubscription) {
  Node talker(*context_, "talker", params_for("talker"));
  auto pub = talker.create_publisher<PoseStamped>("/surface/pose", QosProfile::latched());
  talker.start();
  ASSERT_TRUE(pub->publish(sample_pose(1)));
  ASSERT_TRUE(pub->publish(sample_pose(2)));  // keep last 1: only this one is kept

  Inbox<PoseStamped> late;
  Inbox<PoseStamped> volatile_inbox;
  Node listener(*context_, "listener", params_for("listener"));
  auto latched_sub = listener.create_subscription<PoseStamped>(
      "/surface/pose", QosProfile::latched(),
      [&](const PoseStamped& msg, const MessageInfo& info) { late.add(msg, info, true); });
  auto volatile_sub = listener.create_subscription<PoseStamped>(
      "/surface/pose", QosProfile::default_profile(),
      [&](const PoseStamped& msg, const MessageInfo& info) { volatile_inbox.add(msg, info, true); });
  listener.start();
  ASSERT_TRUE(wait_until([&] { return late.size() >= 1; }))
      << "the late transient-local subscription got no sample";
  ASSERT_TRUE(wait_until([&] { return volatile_sub->matched_count() == 1; }));
  std::this_thread::sleep_for(100ms);
  {
    std::lock_guard<std::mutex> lock(late.mutex);
    ASSERT_EQ(late.messages.size(), 1U) << "keep last 1 must deliver only the newest";
    expect_same_pose(late.messages.front(), sample_pose(2));
  }
  EXPECT_EQ(volatile_inbox.size(), 0U) << "a volatile subscription got history";
}

// Fast DDS can deliver a latched sample from inside create_datareader; on a node whose
// executor already runs, the take job must not race the reader's construction (it did:
// a null DataReader under ASan in CI). Many subscriptions make the window likely to be hit.
TEST_F(NodeTest, LatchedSubscriptionsCreatedOnARunningNodeEachGetTheSample) {
  Node talker(*context_, "talker", params_for("talker"));
  auto pub = talker.create_publisher<PoseStamped>("/surface/pose", QosProfile::latched());
  talker.start();
  ASSERT_TRUE(pub->publish(sample_pose(3)));

  Node listener(*context_, "listener", params_for("listener"));
  listener.start();
  constexpr int kSubscriptions = 40;
  std::vector<Inbox<PoseStamped>> inboxes(kSubscriptions);
  std::vector<std::shared_ptr<Subscription<PoseStamped>>> subs;
  subs.reserve(kSubscriptions);
  for (auto& inbox : inboxes) {
    subs.push_back(listener.create_subscription<PoseStamped>(
        "/surface/pose", QosProfile::latched(),
        [&inbox](const PoseStamped& msg, const MessageInfo& info) { inbox.add(msg, info, true); }));
  }
  for (int i = 0; i < kSubscriptions; ++i) {
    ASSERT_TRUE(wait_until([&] { return inboxes[i].size() >= 1; }))
        << "latched subscription " << i << " got no sample";
  }
}

// ---------------------------------------------------------------- clock

TEST_F(NodeTest, UseSimTimeFollowsClockTopic) {
  Node sim(*context_, "sim_node", params_for("sim_node", {{"use_sim_time", "true"}}));
  Node wall(*context_, "wall_node", params_for("wall_node"));
  EXPECT_TRUE(sim.clock().is_simulation());
  EXPECT_FALSE(wall.clock().is_simulation());
  EXPECT_EQ(sim.now_ns(), 0) << "before the first /clock message, sim time is 0";
  EXPECT_NO_THROW(sim.params().check_all_declared());

  std::atomic<int> ticks{0};
  sim.start();
  auto timer = sim.create_timer(1.0, [&] { ++ticks; });  // 1 s of simulation time

  Node simulator(*context_, "simulator", params_for("simulator"));
  auto clock_pub = simulator.create_publisher<rosgraph_msgs::msg::Clock>(
      "/clock", QosProfile::sensor_data().with_depth(1));
  auto publish_clock = [&](std::int64_t ns) {
    rosgraph_msgs::msg::Clock msg;
    msg.clock(to_time_msg(ns));
    clock_pub->publish(msg);
  };

  const std::int64_t t0 = 1'234'000'000'500LL;
  ASSERT_TRUE(wait_until([&] {
    publish_clock(t0);
    return sim.now_ns() == t0;
  })) << "now_ns() is " << sim.now_ns();
  EXPECT_GT(wall.now_ns(), t0 * 1000) << "a node without use_sim_time must keep wall time";

  // The timer was armed at sim time 0 and t0 is far past its first period: it fires, once.
  ASSERT_TRUE(wait_until([&] { return ticks.load() >= 1; }, 2000ms));
  std::this_thread::sleep_for(50ms);
  const int after_t0 = ticks.load();
  EXPECT_EQ(after_t0, 1);

  const std::int64_t t1 = t0 + 1'000'000'000LL;
  ASSERT_TRUE(wait_until([&] {
    publish_clock(t1);
    return sim.now_ns() == t1;
  }));
  ASSERT_TRUE(wait_until([&] { return ticks.load() == after_t0 + 1; }, 2000ms))
      << "the timer did not follow /clock";
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(ticks.load(), after_t0 + 1) << "fired while /clock stood still";
  timer->cancel();
}

TEST(TimeMessages, RoundTrip) {
  for (const std::int64_t ns : {0LL, 1LL, 999'999'999LL, 1'000'000'000LL, 1'700'000'000'123'456'789LL,
                                -1LL, -1'500'000'000LL}) {
    const auto msg = to_time_msg(ns);
    EXPECT_LT(msg.nanosec(), 1'000'000'000U) << ns;
    EXPECT_EQ(from_time_msg(msg), ns);
  }
  const auto msg = to_time_msg(1'500'000'000LL);
  EXPECT_EQ(msg.sec(), 1);
  EXPECT_EQ(msg.nanosec(), 500'000'000U);
}

// ---------------------------------------------------------------- names

TEST_F(NodeTest, RemappingAppliesToEveryName) {
  Inbox<PoseStamped> inbox;
  Node talker(*context_, "talker", params_for("talker"),
              {{"/chatter", "/remapped/chatter"}, {"relative_from", "/abs_to"},
               {"/abs_from", "relative_to"}});
  EXPECT_EQ(talker.resolve_topic("/chatter"), "/remapped/chatter");
  EXPECT_EQ(talker.resolve_topic("chatter"), "/remapped/chatter");
  EXPECT_EQ(talker.resolve_topic("/untouched"), "/untouched");
  EXPECT_EQ(talker.resolve_topic("untouched"), "/untouched");
  // Launch files may spell either side relative; the result is always absolute.
  EXPECT_EQ(talker.resolve_topic("/relative_from"), "/abs_to");
  EXPECT_EQ(talker.resolve_topic("/abs_from"), "/relative_to");

  Node listener(*context_, "listener", params_for("listener"));
  auto pub = talker.create_publisher<PoseStamped>("chatter", QosProfile::default_profile());
  EXPECT_EQ(pub->topic(), "/remapped/chatter");
  auto sub = listener.create_subscription<PoseStamped>(
      "/remapped/chatter", QosProfile::default_profile(),
      [&](const PoseStamped& msg, const MessageInfo& info) { inbox.add(msg, info, true); });
  listener.start();
  ASSERT_TRUE(wait_until([&] { return pub->matched_count() == 1; }));
  ASSERT_TRUE(pub->publish(sample_pose(3)));
  ASSERT_TRUE(wait_until([&] { return inbox.size() >= 1; }));
  std::lock_guard<std::mutex> lock(inbox.mutex);
  expect_same_pose(inbox.messages.front(), sample_pose(3));
}

TEST_F(NodeTest, InvalidTopicNameThrowsWithTheName) {
  Node node(*context_, "namer", params_for("namer", {}), {{"/to_bad", "/bad//remap"}});
  const auto message_of = [](const std::function<void()>& action) -> std::string {
    try {
      action();
    } catch (const std::exception& error) {
      return error.what();
    }
    return "<no exception>";
  };
  const std::string pub_error = message_of(
      [&] { node.create_publisher<PoseStamped>("/bad name", QosProfile::default_profile()); });
  EXPECT_NE(pub_error.find("/bad name"), std::string::npos) << pub_error;
  EXPECT_NE(pub_error.find("namer"), std::string::npos) << "should name the node: " << pub_error;

  const std::string sub_error = message_of([&] {
    node.create_subscription<PoseStamped>("/1st/topic", QosProfile::default_profile(),
                                          [](const PoseStamped&) {});
  });
  EXPECT_NE(sub_error.find("/1st/topic"), std::string::npos) << sub_error;

  const std::string raw_error = message_of([&] {
    node.create_raw_publisher("/trailing/", "geometry_msgs/msg/PoseStamped",
                              QosProfile::default_profile());
  });
  EXPECT_NE(raw_error.find("/trailing/"), std::string::npos) << raw_error;

  const std::string remap_error = message_of(
      [&] { node.create_publisher<PoseStamped>("/to_bad", QosProfile::default_profile()); });
  EXPECT_NE(remap_error.find("/bad//remap"), std::string::npos) << remap_error;

  EXPECT_THROW(node.resolve_topic(""), std::runtime_error);
}

TEST_F(NodeTest, DdsTopicAndTypeNamesAreRos2s) {
  Node node(*context_, "node", params_for("node"));
  auto pub = node.create_publisher<PoseStamped>("PSM1/measured_cp", QosProfile::default_profile());
  auto sub = node.create_subscription<sensor_msgs::msg::Image>(
      "/pcle/image", QosProfile::sensor_data(), [](const sensor_msgs::msg::Image&) {});
  auto* participant = context_->participant();
  auto* pose_topic = participant->lookup_topicdescription("rt/PSM1/measured_cp");
  ASSERT_NE(pose_topic, nullptr) << "no DDS topic rt/PSM1/measured_cp";
  EXPECT_EQ(pose_topic->get_type_name(), "geometry_msgs::msg::dds_::PoseStamped_");
  auto* image_topic = participant->lookup_topicdescription("rt/pcle/image");
  ASSERT_NE(image_topic, nullptr) << "no DDS topic rt/pcle/image";
  EXPECT_EQ(image_topic->get_type_name(), "sensor_msgs::msg::dds_::Image_");
  EXPECT_EQ(participant->lookup_topicdescription("/PSM1/measured_cp"), nullptr);
  EXPECT_EQ(participant->lookup_topicdescription("PSM1/measured_cp"), nullptr);
}

TEST_F(NodeTest, OneTopicCannotHaveTwoTypesInAProcess) {
  Node node(*context_, "node", params_for("node"));
  auto pub = node.create_publisher<PoseStamped>("/shared", QosProfile::default_profile());
  try {
    node.create_publisher<sensor_msgs::msg::Image>("/shared", QosProfile::default_profile());
    ADD_FAILURE() << "a second type on /shared was accepted";
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("rt/shared"), std::string::npos) << message;
    EXPECT_NE(message.find("sensor_msgs::msg::dds_::Image_"), std::string::npos) << message;
  }
}

// ---------------------------------------------------------------- raw CDR

TEST_F(NodeTest, RawSubscriptionGetsTheTypedPublishersExactCdr) {
  Inbox<RawMessage> inbox;
  Node recorder(*context_, "recorder", params_for("recorder"));
  Node talker(*context_, "talker", params_for("talker"));
  // Raw first: the WireType is registered before the typed support is attached.
  auto raw_sub = recorder.create_raw_subscription(
      "/PSM1/setpoint_cp", "geometry_msgs/msg/PoseStamped", QosProfile::default_profile(),
      [&](const RawMessage& msg, const MessageInfo& info) { inbox.add(msg, info, true); });
  auto pub = talker.create_publisher<PoseStamped>("/PSM1/setpoint_cp",
                                                  QosProfile::default_profile());
  recorder.start();
  ASSERT_TRUE(wait_until([&] { return pub->matched_count() == 1 && raw_sub->matched_count() == 1; }));
  const PoseStamped pose = sample_pose(5);
  ASSERT_TRUE(pub->publish(pose));
  ASSERT_TRUE(wait_until([&] { return inbox.size() >= 1; }));

  std::lock_guard<std::mutex> lock(inbox.mutex);
  const std::vector<std::uint8_t>& bytes = inbox.messages.front().bytes;
  ASSERT_GE(bytes.size(), 4U);
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01) << "plain little-endian CDR (XCDR1)";
  EXPECT_EQ(bytes[2], 0x00);
  EXPECT_EQ(bytes[3], 0x00);
  EXPECT_EQ(bytes, cdr_of(pose)) << "raw bytes differ from the generated serialization";
  // int32 sec right after the header, little endian.
  ASSERT_GE(bytes.size(), 8U);
  const std::uint32_t sec = bytes[4] | (bytes[5] << 8U) | (bytes[6] << 16U) |
                            (static_cast<std::uint32_t>(bytes[7]) << 24U);
  EXPECT_EQ(sec, static_cast<std::uint32_t>(pose.header().stamp().sec()));
}

TEST_F(NodeTest, RawPublishersBytesArriveAtATypedSubscription) {
  Inbox<PoseStamped> inbox;
  Node player(*context_, "player", params_for("player"));
  Node listener(*context_, "listener", params_for("listener"));
  // Typed first this time.
  auto sub = listener.create_subscription<PoseStamped>(
      "/probe/marker_pose", QosProfile::default_profile(),
      [&](const PoseStamped& msg, const MessageInfo& info) { inbox.add(msg, info, true); });
  auto raw_pub = player.create_raw_publisher("/probe/marker_pose", "geometry_msgs/msg/PoseStamped",
                                             QosProfile::default_profile());
  listener.start();
  ASSERT_TRUE(wait_until([&] { return raw_pub->matched_count() == 1 && sub->matched_count() == 1; }));
  const PoseStamped pose = sample_pose(9);
  RawMessage raw{cdr_of(pose)};
  ASSERT_TRUE(raw_pub->publish(raw));
  ASSERT_TRUE(wait_until([&] { return inbox.size() >= 1; }));
  std::lock_guard<std::mutex> lock(inbox.mutex);
  expect_same_pose(inbox.messages.front(), pose);
}

TEST_F(NodeTest, RawPublisherRejectsTooShortPayload) {
  Node player(*context_, "player", params_for("player"));
  auto raw_pub = player.create_raw_publisher("/short", "std_msgs/msg/String",
                                             QosProfile::default_profile());
  EXPECT_FALSE(raw_pub->publish(RawMessage{{0x00, 0x01}})) << "a 2-byte sample has no header";
}

}  // namespace
}  // namespace endoscan::core
