// `endoscan launch`: process groups, signal forwarding, shutdown time, death and respawn.
#include "child_process.hpp"

#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <fstream>
#include <sstream>

namespace {

using endoscan::test::ChildProcess;

std::map<std::string, std::string> environment() {
  return {{"ROS_DOMAIN_ID", std::to_string(endoscan::test::random_domain_id())},
          {"ROS_LOCALHOST_ONLY", "1"}};
}

std::string data(const char* name) { return std::string(TEST_DATA_DIR) + "/" + name; }

std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> children;
  std::ifstream file("/proc/" + std::to_string(parent) + "/task/" + std::to_string(parent) +
                     "/children");
  for (pid_t pid; file >> pid;) children.push_back(pid);
  return children;
}

bool alive(pid_t pid) { return kill(pid, 0) == 0; }

TEST(Launch, RunsEachProcessAndStopsAllWithinTwoSecondsOfCtrlC) {
  ChildProcess launch({ENDOSCAN_EXE, "launch", data("two_process.yaml")}, environment());
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] { return launch.output().find("heard 'hello") != std::string::npos; }, 20.0))
      << launch.output();
  const auto children = children_of(launch.pid());
  ASSERT_EQ(children.size(), 2U) << launch.output();
  const auto start = std::chrono::steady_clock::now();
  launch.signal(SIGINT);
  EXPECT_EQ(launch.wait(5.0), 0) << launch.output();
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(elapsed_s, 2.0);
  for (const pid_t child : children) EXPECT_FALSE(alive(child)) << "child " << child;
}

TEST(Launch, BadParameterFileStopsStartUpWithNonZeroExit) {
  ChildProcess launch({ENDOSCAN_EXE, "launch", data("bad_params_launch.yaml")}, environment());
  const int code = launch.wait(20.0);
  EXPECT_NE(code, 0) << launch.output();
  EXPECT_NE(code, -1) << "launch did not stop by itself";
  EXPECT_NE(launch.output().find("bad_rate.yaml: rate_hz: 5000 is above the maximum 1000"),
            std::string::npos)
      << launch.output();
  EXPECT_NE(launch.output().find("exited with status 2"), std::string::npos) << launch.output();
}

TEST(Launch, LogsAChildsDeathAndRespawnsIt) {
  ChildProcess launch({ENDOSCAN_EXE, "launch", data("respawn.yaml")}, environment());
  ASSERT_TRUE(endoscan::test::wait_until([&] { return children_of(launch.pid()).size() == 2; },
                                         10.0));
  const std::string marker = "started process 'flaky' (pid ";
  ASSERT_TRUE(endoscan::test::wait_until(
      [&] { return launch.output().find(marker) != std::string::npos; }, 10.0));
  const std::string output = launch.output();
  const pid_t flaky = std::stoi(output.substr(output.find(marker) + marker.size()));
  kill(flaky, SIGKILL);
  EXPECT_TRUE(endoscan::test::wait_until([&] {
    return launch.output().find("was killed by signal 9") != std::string::npos &&
           children_of(launch.pid()).size() == 2;
  }, 10.0)) << launch.output();
  EXPECT_NE(launch.output().find("respawning 'flaky'"), std::string::npos) << launch.output();
  launch.signal(SIGTERM);
  EXPECT_EQ(launch.wait(5.0), 0) << launch.output();
}

TEST(Launch, UnknownKeyInLaunchFileIsNamed) {
  const std::string path = "/tmp/endoscan_bad_launch_" + std::to_string(getpid()) + ".yaml";
  std::ofstream(path) << "processes:\n  - name: a\n    componentz: []\n";
  ChildProcess launch({ENDOSCAN_EXE, "launch", path}, environment());
  EXPECT_EQ(launch.wait(10.0), 2);
  EXPECT_NE(launch.output().find("processes[0].componentz: unknown key"), std::string::npos)
      << launch.output();
  std::remove(path.c_str());
}

}  // namespace
