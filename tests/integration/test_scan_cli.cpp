// `endoscan scan` from the command line: a request needs exactly one target, and without a
// running scan executive it says what to check instead of hanging. The full scan through it
// is what ./tools/run.sh does (two regions on the simulator).
#include "child_process.hpp"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

namespace {

using endoscan::test::ChildProcess;

std::map<std::string, std::string> environment() {
  return {{"ROS_DOMAIN_ID", std::to_string(endoscan::test::random_domain_id())}, {"ROS_LOCALHOST_ONLY", "1"}};
}

int scan(std::vector<std::string> args, std::string* output) {
  args.insert(args.begin(), {ENDOSCAN_EXE, "scan"});
  ChildProcess run(args, environment());
  const int code = run.wait(30.0);
  *output = run.output();
  return code;
}

TEST(ScanCli, ARequestNeedsExactlyOneTarget) {
  std::string output;
  EXPECT_NE(scan({"--pattern", "spiral"}, &output), 0);
  EXPECT_NE(output.find("--target-px or --target-m"), std::string::npos) << output;
  EXPECT_NE(scan({"--target-px", "1,2", "--target-m", "0,0,0.07"}, &output), 0);
  EXPECT_NE(output.find("excludes"), std::string::npos) << output;
  EXPECT_NE(scan({"--target-px", "1,2", "--pattern", "zigzag"}, &output), 0);
  EXPECT_NE(scan({"--target-px", "1"}, &output), 0);
  EXPECT_NE(scan({"--target-m", "0,0,0.07", "--width-mm", "9"}, &output), 0);
}

TEST(ScanCli, WithoutAnExecutiveItSaysWhatToCheck) {
  std::string output;
  EXPECT_EQ(scan({"--target-px", "330,230", "--ready-timeout-s", "2"}, &output), 2);
  EXPECT_NE(output.find("no /scan/status from a scan_executive"), std::string::npos) << output;
  EXPECT_NE(output.find("ROS_DOMAIN_ID"), std::string::npos) << output;
}

}  // namespace
