// `endoscan evaluate patterns` from the command line: the whole system (sim, tracker, filter,
// planner, servo, executive, mosaicker as processes) scans one spiral and one raster region of
// the kidney phantom, and each must meet the coverage target: 99 % of the region under
// the true tip's field of view, no gap left. The JSON has the pattern comparison's keys.
#include "evaluation_cli.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>
#include <vector>

namespace {

/// Runs `endoscan evaluate patterns <args>` writing JSON; returns the exit code, the JSON in `json`.
int evaluate_patterns(std::vector<std::string> args, nlohmann::json* json, std::string* output) {
  args.insert(args.begin(), {ENDOSCAN_EXE, "evaluate", "patterns"});
  // The launch file of the main job, from the checkout (ctest runs elsewhere).
  args.insert(args.end(), {"--launch", std::string(ENDOSCAN_SOURCE_DIR) + "/bringup/sim_one_box.yaml"});
  // About 140 s in a release build on 2 cores.
  return endoscan::test::run_with_json(args, "eval_patterns", 360.0, json, output);
}

// Measured (2026-12-13, 2 cores): 100.00 % and no gap for both patterns in each run printed
// (three before the camera-anchored mosaicker, two after).
TEST(EvaluatePatternsCli, BothPatternsCoverTheRegionWithoutGaps) {
  nlohmann::json results;
  std::string output;
  ASSERT_EQ(evaluate_patterns({}, &results, &output), 0) << output;
  ASSERT_EQ(results.at("patterns").size(), 2u) << results.dump(2);
  for (const nlohmann::json& pattern : results.at("patterns")) {
    const std::string name = pattern.at("pattern").get<std::string>();
    SCOPED_TRACE(name + ": " + pattern.dump());
    std::printf("[patterns] %s: %s, coverage %.2f %%, %d gaps, local %.1f s, revisits %.1f s\n", name.c_str(),
                pattern.at("final_state").get<std::string>().c_str(), pattern.at("coverage_percent").get<double>(),
                pattern.at("gap_count").get<int>(), pattern.at("local_time_s").get<double>(),
                pattern.at("revisit_time_s").get<double>());
    EXPECT_EQ(pattern.at("final_state").get<std::string>(), "DONE");
    EXPECT_GE(pattern.at("coverage_percent").get<double>(), 99.0);
    EXPECT_EQ(pattern.at("gap_count").get<int>(), 0);
    EXPECT_GT(pattern.at("contact_samples").get<int>(), 1000) << "the probe scanned in contact";
    EXPECT_GT(pattern.at("local_time_s").get<double>(), 5.0);
  }
  EXPECT_EQ(results.at("patterns").at(0).at("pattern").get<std::string>(), "spiral");
  EXPECT_EQ(results.at("patterns").at(1).at("pattern").get<std::string>(), "raster");
  EXPECT_GT(results.at("patterns").at(1).at("reversals").get<int>(), 5) << "a raster turns at every row";
}

}  // namespace
