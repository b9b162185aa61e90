// `endoscan evaluate tracking` and `endoscan evaluate hand-eye` from the command line, on short
// runs: the JSON has the documented keys, and its figures are within what a working tracker and
// a working hand-eye calibration reach in the simulator (a broken one misses them by far).
#include "child_process.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

using endoscan::test::ChildProcess;

const std::string kScenario = std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml";

/// Runs `endoscan evaluate <args>` writing JSON; returns the exit code, the JSON in `json`.
int evaluate(std::vector<std::string> args, nlohmann::json* json, std::string* output) {
  const std::string json_path = "/tmp/endoscan_eval_marker_" + std::to_string(getpid()) + ".json";
  std::filesystem::remove(json_path);
  args.insert(args.begin(), {ENDOSCAN_EXE, "evaluate"});
  args.insert(args.end(), {"--json", json_path});
  ChildProcess run(args);
  const int code = run.wait(80.0);
  *output = run.output();
  if (code == 0 && std::filesystem::exists(json_path)) {
    std::ifstream in(json_path);
    *json = nlohmann::json::parse(in);
  }
  std::filesystem::remove(json_path);
  return code;
}

void expect_mode_figures(const nlohmann::json& mode, int frames, const std::string& name) {
  EXPECT_EQ(mode.at("frames").get<int>(), frames) << name;
  // The scan path keeps the marker in view nearly all the time.
  EXPECT_GT(mode.at("frames_with_marker").get<int>(), frames * 8 / 10) << name;
  EXPECT_GT(mode.at("detection_rate").get<double>(), 0.8) << name;
  EXPECT_LE(mode.at("detection_rate").get<double>(), 1.0) << name;
  EXPECT_EQ(mode.at("wrong_poses").get<int>(), 0) << name;
  EXPECT_LT(mode.at("trans_mm_mean").get<double>(), 1.0) << name;
  EXPECT_LT(mode.at("rot_deg_mean").get<double>(), 3.0) << name;
  EXPECT_LE(mode.at("trans_mm_median").get<double>(), mode.at("trans_mm_p95").get<double>()) << name;
  EXPECT_LE(mode.at("rot_deg_median").get<double>(), mode.at("rot_deg_p95").get<double>()) << name;
  EXPECT_LT(mode.at("trans_mm_p95").get<double>(), 3.0) << name;
  EXPECT_GT(mode.at("ms_per_frame").get<double>(), 0.0) << name;
}

TEST(EvaluateMarkerCli, TrackingFollowsTheScanMonoAndStereoWithinAMillimetre) {
  nlohmann::json results;
  std::string output;
  ASSERT_EQ(evaluate({"tracking", "--scenario", kScenario, "--frames", "50"}, &results, &output), 0) << output;
  for (const char* key : {"trans_mm_mean", "rot_deg_mean", "detection_rate", "ms_per_frame", "wrong_poses"}) {
    EXPECT_TRUE(results.contains(key)) << key;
  }
  EXPECT_LT(results.at("trans_mm_mean").get<double>(), 1.0);
  EXPECT_GT(results.at("detection_rate").get<double>(), 0.8);
  EXPECT_EQ(results.at("wrong_poses").get<int>(), 0);
  expect_mode_figures(results.at("mono"), 50, "mono");
  expect_mode_figures(results.at("stereo"), 50, "stereo");
  // The instrument really moved: the run is a scan, not a still marker.
  EXPECT_GT(results.at("motion").at("path_mm").get<double>(), 10.0);
  EXPECT_GT(results.at("motion").at("max_marker_speed_mm_s").get<double>(), 3.0);
  EXPECT_NE(output.find("stereo"), std::string::npos) << output;
}

// Two scenarios: the grid phantom's arm draws another calibration error, which once exposed a
// solver that failed on this adapter's half-turn between end effector and marker.
TEST(EvaluateMarkerCli, HandEyePredictsTheMarkerFromTheKinematicsWithinTheTablesRange) {
  for (const std::string& scenario : {kScenario, std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/grid_phantom.yaml"}) {
  SCOPED_TRACE(scenario);
  nlohmann::json results;
  std::string output;
  ASSERT_EQ(evaluate({"hand-eye", "--scenario", scenario, "--poses", "6", "--test-poses", "6", "--frames-per-pose",
                      "2"},
                     &results, &output),
            0)
      << output;
  for (const char* key : {"trans_mm_mae", "rot_deg_mae", "trans_mm_rmse", "rot_deg_rmse", "trans_mm_std",
                          "rot_deg_std", "calibration_poses", "test_poses"}) {
    EXPECT_TRUE(results.contains(key)) << key;
  }
  EXPECT_GE(results.at("calibration_poses").get<int>(), 5);
  EXPECT_GE(results.at("test_poses").get<int>(), 5);
  // Measured: 0.17-0.2 mm and 1.0-1.1 deg over 20 poses on both scenarios.
  EXPECT_LT(results.at("trans_mm_mae").get<double>(), 1.0);
  EXPECT_LT(results.at("rot_deg_mae").get<double>(), 2.0);
  EXPECT_GE(results.at("trans_mm_rmse").get<double>(), results.at("trans_mm_mae").get<double>());
  EXPECT_LT(results.at("calibration").at("residual_trans_mm_rms").get<double>(), 2.0);
  EXPECT_LT(results.at("tracker").at("trans_mm_mae").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(results.at("paper").at("trans_mm").get<double>(), 1.33);
  EXPECT_DOUBLE_EQ(results.at("paper").at("rot_deg_std").get<double>(), 0.37);
  EXPECT_NE(output.find("1.33"), std::string::npos) << output;
  }
}

TEST(EvaluateMarkerCli, BadOptionsAreRefusedWithAReason) {
  nlohmann::json results;
  std::string output;
  EXPECT_NE(evaluate({"tracking", "--scenario", kScenario, "--frames", "5"}, &results, &output), 0);
  EXPECT_NE(output.find("--frames"), std::string::npos) << output;
  EXPECT_NE(evaluate({"hand-eye", "--scenario", "/nonexistent/scenario.yaml"}, &results, &output), 0);
  EXPECT_NE(output.find("scenario"), std::string::npos) << output;
  EXPECT_NE(evaluate({"hand-eye", "--scenario", kScenario, "--poses", "2"}, &results, &output), 0);
  EXPECT_NE(output.find("--poses"), std::string::npos) << output;
}

}  // namespace
