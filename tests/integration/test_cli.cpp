// The endoscan command line against running components: topic tools and start-up errors.
#include "child_process.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace {

using endoscan::test::ChildProcess;

std::map<std::string, std::string> environment(int domain_id) {
  return {{"ROS_DOMAIN_ID", std::to_string(domain_id)}, {"ROS_LOCALHOST_ONLY", "1"}};
}

int count_lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Cli, TopicEchoShowsSamplesFromARunningComponent) {
  const auto env = environment(endoscan::test::random_domain_id());
  ChildProcess talker({ENDOSCAN_EXE, "run", "talker", "-p", "rate_hz:=20", "-p", "text:=echo"},
                      env);
  ChildProcess echo({ENDOSCAN_EXE, "topic", "echo", "/chatter", "-n", "2", "--wait-s", "15"}, env);
  ASSERT_EQ(echo.wait(30.0), 0) << echo.output();
  const std::string output = echo.output();
  EXPECT_NE(output.find("data: 'echo "), std::string::npos) << output;
  EXPECT_EQ(std::count(output.begin(), output.end(), '-'), 6) << "two '---' separators\n"
                                                              << output;
}

TEST(Cli, TopicListShowsTopicsWithRosTypes) {
  const auto env = environment(endoscan::test::random_domain_id());
  ChildProcess talker({ENDOSCAN_EXE, "run", "talker", "-p", "topic:=/listed/here"}, env);
  ChildProcess list({ENDOSCAN_EXE, "topic", "list", "-t", "--wait-s", "3"}, env);
  ASSERT_EQ(list.wait(20.0), 0) << list.output();
  EXPECT_NE(list.output().find("/listed/here [std_msgs/msg/String]"), std::string::npos)
      << list.output();
}

TEST(Cli, TopicEchoWithoutPublisherFailsClearly) {
  ChildProcess echo({ENDOSCAN_EXE, "topic", "echo", "/nobody", "--wait-s", "1"},
                    environment(endoscan::test::random_domain_id()));
  EXPECT_EQ(echo.wait(15.0), 1);
  EXPECT_NE(echo.output().find("no publisher of /nobody"), std::string::npos) << echo.output();
}

TEST(Cli, BadParameterFileGivesOneLineNamingFileKeyAndReason) {
  const std::string file = std::string(TEST_DATA_DIR) + "/bad_rate.yaml";
  ChildProcess run({ENDOSCAN_EXE, "run", "talker", "--params", file},
                   environment(endoscan::test::random_domain_id()));
  EXPECT_EQ(run.wait(15.0), 2);
  const std::string output = run.output();
  EXPECT_EQ(count_lines(output), 1) << output;
  EXPECT_NE(output.find(file), std::string::npos) << output;
  EXPECT_NE(output.find("rate_hz"), std::string::npos) << output;
  EXPECT_NE(output.find("above the maximum 1000"), std::string::npos) << output;
}

TEST(Cli, UnknownParameterOnTheCommandLineIsRejected) {
  ChildProcess run({ENDOSCAN_EXE, "run", "talker", "-p", "rate_hzz:=5"},
                   environment(endoscan::test::random_domain_id()));
  EXPECT_EQ(run.wait(15.0), 2);
  EXPECT_NE(run.output().find("rate_hzz: unknown parameter of node 'talker'"), std::string::npos)
      << run.output();
}

}  // namespace
