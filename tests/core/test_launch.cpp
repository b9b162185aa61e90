// Tests for launch files (load_launch_file: every error names the file and the key path) and
// for ComponentHost (composition on one Context; parameter errors as one line).

#include "endoscan/core/component.hpp"
#include "endoscan/core/host.hpp"
#include "endoscan/core/launch.hpp"

#include "child_process.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace endoscan::core {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

using endoscan::test::wait_until;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// What the test components saw, for the test thread to check.
struct Observations {
  std::mutex mutex;
  std::vector<std::string> node_names;
  std::vector<eprosima::fastdds::dds::DomainParticipant*> participants;
  std::vector<double> rates;
  std::atomic<int> received{0};
  std::atomic<int> destroyed{0};

  void reset() {
    std::lock_guard<std::mutex> lock(mutex);
    node_names.clear();
    participants.clear();
    rates.clear();
    received = 0;
    destroyed = 0;
  }
};
Observations& observed() {
  static Observations observations;
  return observations;
}

// The trivial component: declares two parameters with ranges and records where it runs.
class Probe : public Component {
 public:
  Probe(Node& node, const Params& params) {
    const double rate = params.declare("rate_hz", 10.0, "Publication rate", Range{1.0, 100.0});
    params.declare("text", "hello", "What to say");
    std::lock_guard<std::mutex> lock(observed().mutex);
    observed().node_names.push_back(node.name());
    observed().participants.push_back(node.context().participant());
    observed().rates.push_back(rate);
  }
  ~Probe() override { ++observed().destroyed; }
};

// A publisher on a timer and a subscriber, to run composed.
class Talker : public Component {
 public:
  Talker(Node& node, const Params& params) {
    const double rate = params.declare("rate_hz", 50.0, "Rate", Range{1.0, 1000.0});
    pub_ = node.create_publisher<std_msgs::msg::String>("chatter", QosProfile::default_profile());
    timer_ = node.create_timer(1.0 / rate, [this] {
      std_msgs::msg::String msg;
      msg.data("hello");
      pub_->publish(msg);
    });
  }

 private:
  std::shared_ptr<Publisher<std_msgs::msg::String>> pub_;
  std::shared_ptr<Timer> timer_;
};

class Listener : public Component {
 public:
  Listener(Node& node, const Params&) {
    sub_ = node.create_subscription<std_msgs::msg::String>(
        "chatter", QosProfile::default_profile(), [](const std_msgs::msg::String& msg) {
          if (msg.data() == "hello") ++observed().received;
        });
  }

 private:
  std::shared_ptr<Subscription<std_msgs::msg::String>> sub_;
};

ComponentRegistry test_registry() {
  ComponentRegistry registry;
  registry.add(make_component_info<Probe>("probe", "records what it sees"));
  registry.add(make_component_info<Talker>("talker", "publishes hello"));
  registry.add(make_component_info<Listener>("listener", "counts hellos"));
  return registry;
}

int test_domain_id() {
  static std::atomic<unsigned> counter{0};
  const unsigned seed = static_cast<unsigned>(::getpid()) * 13U + 5U + counter++;
  return 100 + static_cast<int>(seed % 101U);
}

std::unique_ptr<Context> make_context() {
  ContextOptions options;
  options.domain_id = test_domain_id();
  options.participant_name = "core_tests";
  options.transport.localhost_only = true;
  std::unique_ptr<Context> context;
  const Status status = Context::create(options, &context);
  EXPECT_TRUE(status) << status.message();
  return context;
}

class LaunchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() /
           ("endoscan_launch_test_" + std::to_string(::getpid()) + "_" +
            std::to_string(counter++));
    fs::create_directories(dir_ / "bringup");
    fs::create_directories(dir_ / "config");
    params_ = write("config/probe.yaml",
                    "probe:\n"
                    "  ros__parameters:\n"
                    "    rate_hz: 20.0\n"
                    "second:\n"
                    "  ros__parameters:\n"
                    "    rate_hz: 30.0\n");
    registry_ = test_registry();
    observed().reset();
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }

  // The error load_launch_file gives for `text`, written as bringup/launch.yaml.
  std::string launch_error(const std::string& text) {
    const std::string path = write("bringup/launch.yaml", text);
    LaunchFile launch;
    const Status status = load_launch_file(path, registry_, &launch);
    EXPECT_FALSE(status) << "accepted:\n" << text;
    EXPECT_EQ(status.message().find('\n'), std::string::npos)
        << "not one line: " << status.message();
    EXPECT_TRUE(contains(status.message(), path))
        << "does not name the file: " << status.message();
    return status.message();
  }

  fs::path dir_;
  std::string params_;
  ComponentRegistry registry_;
};

// ---------------------------------------------------------------- parsing

TEST_F(LaunchTest, ValidFileParses) {
  const std::string path = write("bringup/launch.yaml",
                                 "environment:\n"
                                 "  ROS_LOCALHOST_ONLY: \"1\"\n"
                                 "processes:\n"
                                 "  - name: first\n"
                                 "    components:\n"
                                 "      - component: probe\n"
                                 "        params: ../config/probe.yaml\n"
                                 "  - name: second_process\n"
                                 "    respawn: true\n"
                                 "    respawn_delay_s: 0.5\n"
                                 "    environment: {ENDOSCAN_LOG_LEVEL: debug}\n"
                                 "    components:\n"
                                 "      - component: probe\n"
                                 "        name: second\n"
                                 "        params: [../config/probe.yaml]\n"
                                 "        parameters: {rate_hz: \"5\", text: hi}\n"
                                 "        remap: {/chatter: /other}\n");
  LaunchFile launch;
  const Status status = load_launch_file(path, registry_, &launch);
  ASSERT_TRUE(status) << status.message();
  EXPECT_EQ(launch.path, path);
  EXPECT_EQ(launch.environment.at("ROS_LOCALHOST_ONLY"), "1");
  ASSERT_EQ(launch.processes.size(), 2U);

  const LaunchProcess& first = launch.processes[0];
  EXPECT_EQ(first.name, "first");
  EXPECT_FALSE(first.respawn);
  ASSERT_EQ(first.components.size(), 1U);
  EXPECT_EQ(first.components[0].component, "probe");
  EXPECT_EQ(first.components[0].node_name, "probe") << "node name defaults to the component";
  ASSERT_EQ(first.components[0].param_files.size(), 1U);
  // Relative to the launch file's folder.
  EXPECT_TRUE(fs::equivalent(first.components[0].param_files[0], params_))
      << first.components[0].param_files[0];

  const LaunchProcess& second = launch.processes[1];
  EXPECT_TRUE(second.respawn);
  EXPECT_DOUBLE_EQ(second.respawn_delay_s, 0.5);
  EXPECT_EQ(second.environment.at("ENDOSCAN_LOG_LEVEL"), "debug");
  ASSERT_EQ(second.components.size(), 1U);
  const ComponentSpec& spec = second.components[0];
  EXPECT_EQ(spec.node_name, "second");
  ASSERT_EQ(spec.overrides.size(), 2U);
  EXPECT_EQ(spec.remappings.at("/chatter"), "/other");
  EXPECT_TRUE(contains(spec.overrides_source, path)) << spec.overrides_source;
  EXPECT_TRUE(contains(spec.overrides_source, "processes[1].components[0].parameters"))
      << spec.overrides_source;
}

TEST_F(LaunchTest, UnknownTopLevelKey) {
  const std::string message = launch_error(
      "procesess:\n"
      "  - name: p\n"
      "    components: [{component: probe}]\n");
  EXPECT_TRUE(contains(message, "procesess")) << message;
  EXPECT_TRUE(contains(message, "unknown key")) << message;
}

TEST_F(LaunchTest, UnknownProcessKey) {
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components: [{component: probe}]\n"
      "  - name: q\n"
      "    respwan: true\n"
      "    components: [{component: probe, name: other}]\n");
  EXPECT_TRUE(contains(message, "processes[1].respwan")) << message;
  EXPECT_TRUE(contains(message, "unknown key")) << message;
}

TEST_F(LaunchTest, UnknownComponentKey) {
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components:\n"
      "      - component: probe\n"
      "        param: ../config/probe.yaml\n");
  EXPECT_TRUE(contains(message, "processes[0].components[0].param")) << message;
  EXPECT_TRUE(contains(message, "unknown key")) << message;
}

TEST_F(LaunchTest, UnknownComponent) {
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components:\n"
      "      - component: probe\n"
      "      - component: prbe\n"
      "        name: typo\n");
  EXPECT_TRUE(contains(message, "processes[0].components[1].component")) << message;
  EXPECT_TRUE(contains(message, "prbe")) << message;
}

TEST_F(LaunchTest, MissingComponentKey) {
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components:\n"
      "      - name: nameless\n");
  EXPECT_TRUE(contains(message, "processes[0].components[0].component")) << message;
  EXPECT_TRUE(contains(message, "missing")) << message;
}

TEST_F(LaunchTest, MissingProcessName) {
  const std::string message = launch_error(
      "processes:\n"
      "  - components: [{component: probe}]\n");
  EXPECT_TRUE(contains(message, "processes[0].name")) << message;
}

TEST_F(LaunchTest, MissingParamsFile) {
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components:\n"
      "      - component: probe\n"
      "        params: [../config/probe.yaml, ../config/nope.yaml]\n");
  EXPECT_TRUE(contains(message, "processes[0].components[0].params")) << message;
  EXPECT_TRUE(contains(message, "nope.yaml")) << message;
}

TEST_F(LaunchTest, DuplicateNodeNames) {
  // Same name in two processes: they would collide on the ROS graph.
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components:\n"
      "      - component: probe\n"
      "        name: twin\n"
      "  - name: q\n"
      "    components:\n"
      "      - component: talker\n"
      "      - component: probe\n"
      "        name: twin\n");
  EXPECT_TRUE(contains(message, "twin")) << message;
  EXPECT_TRUE(contains(message, "duplicate")) << message;
  EXPECT_TRUE(contains(message, "processes[1].components[1]"))
      << "should name the key path of the duplicate: " << message;

  // A default node name (the component's) counts too.
  const std::string defaulted = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components:\n"
      "      - component: probe\n"
      "      - component: probe\n");
  EXPECT_TRUE(contains(defaulted, "'probe'")) << defaulted;
  EXPECT_TRUE(contains(defaulted, "processes[0].components[1]")) << defaulted;
}

TEST_F(LaunchTest, DuplicateProcessNames) {
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components: [{component: probe}]\n"
      "  - name: p\n"
      "    components: [{component: talker}]\n");
  EXPECT_TRUE(contains(message, "processes[1].name")) << message;
  EXPECT_TRUE(contains(message, "duplicate")) << message;
}

TEST_F(LaunchTest, EmptyOrMissingProcessesList) {
  for (const std::string text : {"processes: []\n", "processes:\n", "environment: {A: b}\n",
                                 "processes: {name: p}\n"}) {
    const std::string message = launch_error(text);
    EXPECT_TRUE(contains(message, "processes")) << text << " -> " << message;
    EXPECT_TRUE(contains(message, "non-empty list")) << text << " -> " << message;
  }
}

TEST_F(LaunchTest, EmptyComponentsList) {
  const std::string message = launch_error(
      "processes:\n"
      "  - name: p\n"
      "    components: []\n");
  EXPECT_TRUE(contains(message, "processes[0].components")) << message;
}

TEST_F(LaunchTest, MalformedYamlNamesFileAndLine) {
  const std::string path = write("bringup/launch.yaml",
                                 "processes:\n"
                                 "  - name: p\n"
                                 "    components: [{component: probe}\n");
  LaunchFile launch;
  const Status status = load_launch_file(path, registry_, &launch);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), path + ":")) << status.message();
  EXPECT_FALSE(contains(status.message(), path + ":0:")) << status.message();
}

TEST_F(LaunchTest, WrongValueTypeNamesFileAndLine) {
  const std::string path = write("bringup/launch.yaml",
                                 "processes:\n"
                                 "  - name: p\n"
                                 "    respawn: sometimes\n"
                                 "    components: [{component: probe}]\n");
  LaunchFile launch;
  const Status status = load_launch_file(path, registry_, &launch);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), path + ":3")) << status.message();
}

TEST_F(LaunchTest, MissingLaunchFile) {
  const std::string path = (dir_ / "bringup/none.yaml").string();
  LaunchFile launch;
  const Status status = load_launch_file(path, registry_, &launch);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), path)) << status.message();
}

TEST_F(LaunchTest, ShippedDemoLaunchFileIsValidForItsComponents) {
  // bringup/demo.yaml names the demo's talker and listener; our registry has those names.
  LaunchFile launch;
  const Status status = load_launch_file(std::string(ENDOSCAN_SOURCE_DIR) + "/bringup/demo.yaml",
                                         registry_, &launch);
  ASSERT_TRUE(status) << status.message();
  EXPECT_FALSE(launch.processes.empty());
}

// ---------------------------------------------------------------- ComponentHost

TEST_F(LaunchTest, HostReportsABadValueAsTheOneLineParameterError) {
  ComponentHost host(registry_, make_context());
  ComponentSpec spec;
  spec.component = "probe";
  spec.overrides = {{"rate_hz", "500"}};
  const Status status = host.add(spec);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(), "command line: rate_hz: 500 is above the maximum 100");
  EXPECT_EQ(host.last_params(), nullptr) << "a failed add must not leave an instance";
  EXPECT_EQ(observed().destroyed.load(), 0) << "the component was never constructed";
}

TEST_F(LaunchTest, HostReportsABadValueFromAFileWithTheFile) {
  const std::string bad = write("config/bad.yaml",
                                "probe:\n"
                                "  ros__parameters:\n"
                                "    rate_hz: 0.5\n");
  ComponentHost host(registry_, make_context());
  ComponentSpec spec;
  spec.component = "probe";
  spec.param_files = {bad};
  const Status status = host.add(spec);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message(), bad + ": rate_hz: 0.5 is below the minimum 1");
}

TEST_F(LaunchTest, HostRejectsUnknownKeysAfterConstruction) {
  const std::string typo = write("config/typo.yaml",
                                 "probe:\n"
                                 "  ros__parameters:\n"
                                 "    rate_hz: 20.0\n"
                                 "    rate: 30.0\n");
  ComponentHost host(registry_, make_context());
  ComponentSpec spec;
  spec.component = "probe";
  spec.param_files = {typo};
  const Status status = host.add(spec);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message().rfind(typo + ": rate: unknown parameter", 0), 0U) << status.message();
  EXPECT_EQ(status.message().find('\n'), std::string::npos) << status.message();
  EXPECT_EQ(observed().destroyed.load(), 1) << "the rejected component must be destroyed";
  EXPECT_EQ(host.last_params(), nullptr);
}

TEST_F(LaunchTest, HostReportsMalformedFileAndMissingSection) {
  const std::string broken = write("config/broken.yaml", "probe:\n  ros__parameters: [1,\n");
  ComponentHost host(registry_, make_context());
  ComponentSpec spec;
  spec.component = "probe";
  spec.param_files = {broken};
  Status status = host.add(spec);
  ASSERT_FALSE(status);
  EXPECT_EQ(status.message().rfind(broken + ":", 0), 0U) << status.message();

  spec.param_files = {params_};
  spec.node_name = "nobody";
  status = host.add(spec);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), params_)) << status.message();
  EXPECT_TRUE(contains(status.message(), "nobody")) << status.message();
}

TEST_F(LaunchTest, HostRejectsUnknownComponent) {
  ComponentHost host(registry_, make_context());
  ComponentSpec spec;
  spec.component = "nonexistent";
  const Status status = host.add(spec);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), "nonexistent")) << status.message();
}

TEST_F(LaunchTest, LaunchFileParameterErrorNamesTheLaunchFileAndKeyPath) {
  const std::string path = write("bringup/launch.yaml",
                                 "processes:\n"
                                 "  - name: p\n"
                                 "    components:\n"
                                 "      - component: probe\n"
                                 "        parameters: {rate_hz: \"1000\"}\n");
  LaunchFile launch;
  const Status loaded = load_launch_file(path, registry_, &launch);
  ASSERT_TRUE(loaded) << loaded.message();
  ComponentHost host(registry_, make_context());
  const Status status = host.add(launch.processes[0].components[0]);
  ASSERT_FALSE(status);
  EXPECT_TRUE(contains(status.message(), path)) << status.message();
  EXPECT_TRUE(contains(status.message(), "processes[0].components[0].parameters"))
      << status.message();
  EXPECT_TRUE(contains(status.message(), "rate_hz: 1000 is above the maximum 100"))
      << status.message();
}

TEST_F(LaunchTest, ComposedComponentsShareOneParticipant) {
  ComponentHost host(registry_, make_context());
  ComponentSpec first;
  first.component = "probe";
  first.param_files = {params_};
  ComponentSpec second = first;
  second.node_name = "second";
  second.overrides = {{"rate_hz", "40"}};
  ASSERT_TRUE(host.add(first));
  ASSERT_TRUE(host.add(second));
  ASSERT_NE(host.last_params(), nullptr);
  EXPECT_EQ(host.last_params()->node_name(), "second");
  {
    std::lock_guard<std::mutex> lock(observed().mutex);
    ASSERT_EQ(observed().participants.size(), 2U);
    EXPECT_NE(observed().participants[0], nullptr);
    EXPECT_EQ(observed().participants[0], observed().participants[1])
        << "composed components must share the process's DomainParticipant";
    EXPECT_EQ(observed().node_names, (std::vector<std::string>{"probe", "second"}));
    // Each node got its own section, and the override beat the file.
    EXPECT_EQ(observed().rates, (std::vector<double>{20.0, 40.0}));
  }
  host.stop_all();
  EXPECT_EQ(observed().destroyed.load(), 2);
  EXPECT_EQ(host.last_params(), nullptr);
}

TEST_F(LaunchTest, ComposedTalkerAndListenerExchangeMessages) {
  ComponentHost host(registry_, make_context());
  ComponentSpec talker;
  talker.component = "talker";
  talker.overrides = {{"rate_hz", "100"}};
  ComponentSpec listener;
  listener.component = "listener";
  ASSERT_TRUE(host.add(talker));
  ASSERT_TRUE(host.add(listener));
  host.start_all();
  EXPECT_TRUE(wait_until([] { return observed().received.load() >= 3; }))
      << "received " << observed().received.load();
  host.stop_all();
  const int after_stop = observed().received.load();
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(observed().received.load(), after_stop) << "callbacks ran after stop_all()";
}

}  // namespace
}  // namespace endoscan::core
