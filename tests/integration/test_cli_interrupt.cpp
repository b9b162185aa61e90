// Ctrl-C (SIGINT) or SIGTERM to a command that runs a whole system for minutes: the command
// stops the launch it started and exits with 128 + the signal. (It ignored both before: they
// are blocked for the whole process so that `launch` can take them synchronously, and an
// evaluation never took them.)
#include "child_process.hpp"

#include <gtest/gtest.h>

#include <signal.h>

#include <cerrno>
#include <filesystem>
#include <regex>
#include <string>

namespace {

using endoscan::test::ChildProcess;
using endoscan::test::wait_until;

const std::regex kLaunched(R"(launched (\S+) on ROS_DOMAIN_ID \d+ \(pid (\d+),)");

int launched_pid(const std::string& output) {
  std::smatch match;
  return std::regex_search(output, match, kLaunched) ? std::stoi(match[2]) : -1;
}

/// The evaluation's temporary folder (where it wrote the launch file).
std::filesystem::path work_dir_of(const std::string& output) {
  std::smatch match;
  return std::regex_search(output, match, kLaunched) ? std::filesystem::path(match[1].str()).parent_path()
                                                     : std::filesystem::path();
}

void expect_interrupt_stops_the_launch(int signal_number) {
  const std::string json_path = "/tmp/endoscan_interrupt_" + std::to_string(getpid()) + ".json";
  ChildProcess evaluation({ENDOSCAN_EXE, "evaluate", "patterns", "--launch",
                           std::string(ENDOSCAN_SOURCE_DIR) + "/bringup/sim_one_box.yaml", "--json", json_path});
  ASSERT_TRUE(wait_until([&] { return launched_pid(evaluation.output()) > 0 || !evaluation.running(); }, 60.0))
      << evaluation.output();
  const int launch_pid = launched_pid(evaluation.output());
  ASSERT_GT(launch_pid, 0) << "no launch reported:\n" << evaluation.output();
  evaluation.signal(signal_number);
  // The launch has 20 s to save and stop; our grace beyond that is 20 s more.
  EXPECT_EQ(evaluation.wait(40.0), 128 + signal_number) << evaluation.output();
  EXPECT_NE(evaluation.output().find("stopping what this command started"), std::string::npos) << evaluation.output();
  errno = 0;
  EXPECT_EQ(kill(launch_pid, 0), -1) << "the launch (pid " << launch_pid << ") outlived the evaluation";
  EXPECT_EQ(errno, ESRCH);
  const std::filesystem::path work_dir = work_dir_of(evaluation.output());
  EXPECT_FALSE(work_dir.empty());
  EXPECT_FALSE(std::filesystem::exists(work_dir)) << work_dir << " was left behind";
}

TEST(CliInterrupt, SigintStopsTheLaunchedSystemAndExits) { expect_interrupt_stops_the_launch(SIGINT); }

TEST(CliInterrupt, SigtermStopsTheLaunchedSystemAndExits) { expect_interrupt_stops_the_launch(SIGTERM); }

}  // namespace
