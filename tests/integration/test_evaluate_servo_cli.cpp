// `endoscan evaluate servo` from the command line on one short trial: the JSON has Table II's
// keys, visual servoing keeps the true tip within the target (0.10 mm, 0.6 deg) while
// kinematics alone errs several times more on the same trajectory, and bad options are refused.
#include "evaluation_cli.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace {

const std::string kScenario = std::string(ENDOSCAN_SOURCE_DIR) + "/config/sim/kidney_phantom.yaml";

/// Runs `endoscan evaluate servo <args>` writing JSON; returns the exit code, the JSON in `json`.
int evaluate_servo(std::vector<std::string> args, nlohmann::json* json, std::string* output) {
  args.insert(args.begin(), {ENDOSCAN_EXE, "evaluate", "servo"});
  // 13 s in a release build, about 6 times that under ASan.
  return endoscan::test::run_with_json(args, "eval_servo", 300.0, json, output);
}

void expect_stats_keys(const nlohmann::json& stats, const std::string& name) {
  for (const char* key : {"trans_mm_mean", "trans_mm_std", "rot_deg_mean", "rot_deg_std"}) {
    ASSERT_TRUE(stats.contains(key)) << name << " " << key;
    EXPECT_GE(stats.at(key).get<double>(), 0.0) << name << " " << key;
  }
}

// One trial of a 1 mm spiral at 2 mm/s after the approach: 8 s simulated per mode, 13 s in all.
// Measured: this trial VS 0.059 mm / 0.15 deg, KM 0.25 mm / 0.78 deg; 5 full trials VS 0.042 mm
// / 0.12 deg, KM 0.30 mm / 0.75 deg.
TEST(EvaluateServoCli, VisualServoingMeetsTheTargetAndBeatsKinematicsOnly) {
  nlohmann::json results;
  std::string output;
  ASSERT_EQ(evaluate_servo({"--scenario", kScenario, "--trials", "1", "--width-mm", "1.0", "--scan-speed-mm-s", "2"},
                           &results, &output),
            0)
      << output;
  ASSERT_EQ(results.at("trials").size(), 1u);
  const nlohmann::json& trial = results.at("trials").at(0);
  expect_stats_keys(trial.at("vs"), "trial vs");
  expect_stats_keys(trial.at("km"), "trial km");
  const nlohmann::json& vs = results.at("total").at("vs");
  const nlohmann::json& km = results.at("total").at("km");
  expect_stats_keys(vs, "total vs");
  expect_stats_keys(km, "total km");
  // Every control step counted, the marker tracked on every frame, nothing held back.
  EXPECT_GT(vs.at("steps").get<int>(), 500);
  EXPECT_EQ(vs.at("steps").get<int>(), km.at("steps").get<int>());
  EXPECT_EQ(trial.at("vs").at("tracked_frames").get<int>(), trial.at("vs").at("frames").get<int>());
  EXPECT_EQ(trial.at("vs").at("commands_held").get<int>(), 0);
  // The target for VS, and KM clearly worse on the same path.
  EXPECT_LE(vs.at("trans_mm_mean").get<double>(), 0.10);
  EXPECT_LE(vs.at("rot_deg_mean").get<double>(), 0.6);
  EXPECT_GT(km.at("trans_mm_mean").get<double>(), 2.0 * vs.at("trans_mm_mean").get<double>());
  EXPECT_GT(km.at("rot_deg_mean").get<double>(), 2.0 * vs.at("rot_deg_mean").get<double>());
  // The trial really moved: an approach of 10-20 mm plus the spiral.
  EXPECT_GT(trial.at("path_mm").get<double>(), 15.0);
  EXPECT_DOUBLE_EQ(results.at("paper").at("vs").at("trans_mm_mean").get<double>(), 0.211);
  EXPECT_NE(output.find("0.211"), std::string::npos) << output;
  EXPECT_NE(output.find("trial 1/1"), std::string::npos) << output;
}

TEST(EvaluateServoCli, BadOptionsAreRefusedWithAReason) {
  nlohmann::json results;
  std::string output;
  EXPECT_NE(evaluate_servo({"--scenario", kScenario, "--trials", "0"}, &results, &output), 0);
  EXPECT_NE(output.find("--trials"), std::string::npos) << output;
  EXPECT_NE(evaluate_servo({"--scenario", kScenario, "--pattern", "zigzag"}, &results, &output), 0);
  EXPECT_NE(output.find("--pattern"), std::string::npos) << output;
  EXPECT_NE(evaluate_servo({"--scenario", "/nonexistent/scenario.yaml"}, &results, &output), 0);
  EXPECT_NE(output.find("scenario"), std::string::npos) << output;
  EXPECT_NE(evaluate_servo({"--scenario", kScenario, "--hand-eye", "/nonexistent/hand_eye.yaml"}, &results, &output),
            0);
  EXPECT_NE(output.find("--hand-eye"), std::string::npos) << output;
  EXPECT_NE(evaluate_servo({"--scenario", kScenario, "--min-approach-mm", "25", "--max-approach-mm", "5"}, &results,
                           &output),
            0);
}

}  // namespace
