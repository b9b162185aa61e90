// `endoscan evaluate patterns` and `endoscan evaluate mosaic-accuracy`: bad options are
// refused at once with a message naming the option, before anything is launched. A full run
// scans the simulator for minutes (see the README); the analyses are tested in tests/tools.
#include "child_process.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using endoscan::test::ChildProcess;

struct CliRun {
  int code = -1;
  std::string output;
};

CliRun evaluate(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {ENDOSCAN_EXE, "evaluate"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess run(argv);
  CliRun result;
  result.code = run.wait(20.0);
  result.output = run.output();
  return result;
}

void expect_refused(const std::vector<std::string>& args, const std::string& mention) {
  const CliRun run = evaluate(args);
  EXPECT_NE(run.code, 0) << run.output;
  EXPECT_NE(run.code, -1) << "still running: " << run.output;
  EXPECT_NE(run.output.find(mention), std::string::npos) << run.output;
}

TEST(EvaluateScanCli, PatternsRefusesBadOptions) {
  expect_refused({"patterns", "--width-mm", "0"}, "--width-mm");
  expect_refused({"patterns", "--width-mm", "9"}, "--width-mm");
  expect_refused({"patterns", "--target-px", "10"}, "--target-px");
  expect_refused({"patterns", "--scenario", "/nonexistent/scenario.yaml"}, "--scenario");
  expect_refused({"patterns", "--launch", "/nonexistent/launch.yaml"}, "--launch");
  expect_refused({"patterns", "--no-such-option"}, "--no-such-option");
}

TEST(EvaluateScanCli, MosaicAccuracyRefusesBadOptions) {
  expect_refused({"mosaic-accuracy", "--scans", "0"}, "--scans");
  expect_refused({"mosaic-accuracy", "--scans", "many"}, "--scans");
  expect_refused({"mosaic-accuracy", "--scan-timeout-s", "-1"}, "--scan-timeout-s");
  expect_refused({"mosaic-accuracy", "--target-px", "1,2,3"}, "--target-px");
}

TEST(EvaluateScanCli, BothAreListedInTheHelp) {
  const CliRun run = evaluate({"--help"});
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("patterns"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("mosaic-accuracy"), std::string::npos) << run.output;
}

}  // namespace
