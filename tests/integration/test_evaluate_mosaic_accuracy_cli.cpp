// `endoscan evaluate mosaic-accuracy` from the command line: the whole system scans the grid
// phantom three times (2 mm rasters at the same target), and the mosaics must meet the issue's
// grid target (30 um or less, pooled over the three, rigid fit) and the paper's repeatability
// (the imaged areas within 150 um of their mean). Every scan must end DONE with a fitted grid.
#include "evaluation_cli.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>
#include <vector>

namespace {

int evaluate_mosaic_accuracy(nlohmann::json* json, std::string* output) {
  const std::string source = ENDOSCAN_SOURCE_DIR;
  const std::vector<std::string> argv = {ENDOSCAN_EXE, "evaluate", "mosaic-accuracy", "--scans", "3",
                                         "--launch", source + "/bringup/sim_one_box.yaml",
                                         "--scenario", source + "/config/sim/grid_phantom.yaml"};
  // About 7 min in a release build on 2 cores.
  return endoscan::test::run_with_json(argv, "eval_mosaic_accuracy", 840.0, json, output);
}

TEST(EvaluateMosaicAccuracyCli, TheGridErrorIsWithinTheTargetAndTheScansRepeat) {
  nlohmann::json results;
  std::string output;
  ASSERT_EQ(evaluate_mosaic_accuracy(&results, &output), 0) << output;
  ASSERT_EQ(results.at("scans").size(), 3u) << results.dump(2);
  for (const nlohmann::json& scan : results.at("scans")) {
    SCOPED_TRACE(scan.at("region_id").get<std::string>());
    EXPECT_EQ(scan.at("final_state").get<std::string>(), "DONE");
    // The pooled figure leaves out a mosaic the fit could not take: that must fail here.
    ASSERT_TRUE(scan.contains("grid")) << "not fitted: " << scan.value("grid_error", std::string("?"));
    const nlohmann::json& grid = scan.at("grid");
    std::printf("[mosaic-accuracy] %s: grid RMS %.1f um (max %.1f), %d features, lines %d+%d, track RMS %.1f um\n",
                scan.at("region_id").get<std::string>().c_str(), grid.at("rms_um").get<double>(),
                grid.at("max_um").get<double>(), grid.at("features").get<int>(), grid.at("lines_u").get<int>(),
                grid.at("lines_v").get<int>(), scan.at("track").at("rms_um").get<double>());
    EXPECT_GE(grid.at("lines_u").get<int>(), 2);
    EXPECT_GE(grid.at("lines_v").get<int>(), 2);
    EXPECT_GT(grid.at("features").get<int>(), 20);
  }
  const nlohmann::json& pooled = results.at("grid");
  const nlohmann::json& repeat = results.at("repeatability");
  std::printf("[mosaic-accuracy] pooled grid RMS %.1f um (target %.0f); repeatability %.1f um (max %.1f)\n",
              pooled.at("rms_um").get<double>(), pooled.at("target_um").get<double>(),
              repeat.at("deviation_um_mean").get<double>(), repeat.at("deviation_um_max").get<double>());
  EXPECT_LE(pooled.at("rms_um").get<double>(), pooled.at("target_um").get<double>());
  EXPECT_LE(repeat.at("deviation_um_mean").get<double>(), repeat.at("paper_um").at(1).get<double>());
}

}  // namespace
