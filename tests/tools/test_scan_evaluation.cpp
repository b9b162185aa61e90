// Tests of the scan evaluations' DDS-free analyses: the grid fit on synthetic grid mosaics of
// known pitch, pose and distortion, the registration of two mosaics, and the coverage and
// backlash analysis of a synthetic ScanRecord built from the planner's own patterns.
#include "scan_evaluation.hpp"

#include "endoscan/scan/local_trajectory.hpp"
#include "endoscan/sim/micro_texture.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <vector>

namespace endoscan::cli {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kUmPerPx = 0.8;  // the mosaicker's (240 um on 300 px)
constexpr std::int64_t kT0 = 2'000'000'000;

double wrap(double x, double period) { return x - period * std::round(x / period); }

/// A mosaic of the printed grid (1 mm pitch, 0.1 mm lines, 0.2 mm holes in the squares) seen
/// through grid = scale * R(deg) * q + t + distortion(q), q in mosaic um from the centre;
/// outside a disc of radius_um nothing was imaged (0).
struct SyntheticGrid {
  double scale = 1.0;
  double rotation_deg = 17.0;
  Eigen::Vector2d t_um = Eigen::Vector2d(130.0, -240.0);
  std::function<Eigen::Vector2d(const Eigen::Vector2d&)> distortion = [](const Eigen::Vector2d&) {
    return Eigen::Vector2d::Zero();
  };
  int size_px = 3000;        // 2.4 mm: a 2 mm raster and the 240 um view
  double radius_um = 1150.0;

  cv::Mat render() const {
    cv::Mat image(size_px, size_px, CV_8U);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> fibre(0.0, 1.0);
    const Eigen::Rotation2Dd rotation(rotation_deg * kPi / 180.0);
    const double c = 0.5 * (size_px - 1);
    for (int r = 0; r < size_px; ++r) {
      for (int col = 0; col < size_px; ++col) {
        const Eigen::Vector2d q = kUmPerPx * Eigen::Vector2d(col - c, r - c);
        const Eigen::Vector2d g = scale * (rotation * q) + t_um + distortion(q);
        image.at<std::uint8_t>(r, col) = q.norm() > radius_um ? 0 : level(g, fibre(rng));
      }
    }
    return image;
  }

  static std::uint8_t level(const Eigen::Vector2d& g, double fibrous) {
    const Eigen::Vector2d hole(wrap(g.x() - 500.0, 1000.0), wrap(g.y() - 500.0, 1000.0));
    if (hole.norm() < 100.0) return 0;
    if (std::abs(wrap(g.x(), 1000.0)) < 50.0 || std::abs(wrap(g.y(), 1000.0)) < 50.0) return 10;
    return static_cast<std::uint8_t>(255.0 * (0.4 + 0.6 * fibrous));
  }
};

TEST(GridFit, AnExactGridFitsToAFewMicrometres) {
  const SyntheticGrid grid;
  GridFit fit;
  ASSERT_TRUE(fit_grid(grid.render(), kUmPerPx, GridLayout{}, &fit));
  EXPECT_GE(fit.lines_u, 2);
  EXPECT_GE(fit.lines_v, 2);
  EXPECT_GT(fit.features, 60);  // >= 4 lines across a 2.3 mm mosaic, 50 um segments clear of crossings
  EXPECT_GE(fit.holes, 3);
  EXPECT_LT(fit.rms_um, 4.0);
  EXPECT_LT(fit.max_um, 12.0);
  EXPECT_NEAR(fit.scale, 1.0, 0.005);
  EXPECT_LT(fit.free_rms_um, 4.0);
  // The grid looks the same every 90 degrees.
  EXPECT_NEAR(std::remainder(fit.rotation_deg - grid.rotation_deg, 90.0), 0.0, 0.3);
}

// A hole blended 200 um from where the lines put it (frames placed off): the largest residual
// is that hole's, and the split RMS says the lines are fine.
TEST(GridFit, AMisplacedHoleIsTheWorstFeatureAndShowsInTheHolesRms) {
  SyntheticGrid grid;
  grid.rotation_deg = 0.0;
  grid.t_um = Eigen::Vector2d::Zero();
  // The hole at grid (500, 500) drawn at (700, 500): the mosaic point q = g, 0.8 um a pixel.
  cv::Mat image = grid.render();
  const double c = 0.5 * (grid.size_px - 1);
  const auto px = [&](double um) { return static_cast<int>(std::lround(c + um / kUmPerPx)); };
  cv::circle(image, {px(500.0), px(500.0)}, static_cast<int>(100.0 / kUmPerPx) + 1, cv::Scalar(200), cv::FILLED);
  cv::circle(image, {px(700.0), px(500.0)}, static_cast<int>(100.0 / kUmPerPx), cv::Scalar(0), cv::FILLED);
  GridFit fit;
  ASSERT_TRUE(fit_grid(image, kUmPerPx, GridLayout{}, &fit));
  EXPECT_GT(fit.max_um, 150.0);
  EXPECT_TRUE(fit.worst_is_hole);
  EXPECT_NEAR(fit.worst_xy_um.x(), 700.0, 5.0);
  EXPECT_NEAR(fit.worst_xy_um.y(), 500.0, 5.0);
  EXPECT_GT(fit.hole_rms_um, 50.0);
  EXPECT_LT(fit.line_rms_um, 5.0);
  // Each hole with its offset: the moved one 200 um off along x, the others where they belong.
  ASSERT_FALSE(fit.holes_xy_residual_um.empty());
  int moved = 0;
  for (const auto& [xy, residual] : fit.holes_xy_residual_um) {
    const bool is_moved = (xy - Eigen::Vector2d(700.0, 500.0)).norm() < 5.0;
    moved += is_moved ? 1 : 0;
    EXPECT_NEAR(std::abs(residual.x()), is_moved ? 200.0 : 0.0, 20.0) << xy.transpose();
    EXPECT_LT(std::abs(residual.y()), 20.0) << xy.transpose();
  }
  EXPECT_EQ(moved, 1);
}

// `endoscan evaluate mosaic-accuracy --saved DIR`: the mosaics a mosaicker saved, fitted
// without a scan; a folder without any is an error that says what to pass.
TEST(SavedMosaics, EveryMosaicInTheFolderIsFitted) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("endoscan_saved_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  MosaicAccuracyResults empty;
  const core::Status none = evaluate_saved_mosaics(dir.string(), 2.0, &empty);
  ASSERT_FALSE(none);
  EXPECT_NE(none.message().find("save_dir"), std::string::npos) << none.message();
  for (const char* region : {"b", "a"}) {
    ASSERT_TRUE(cv::imwrite((dir / ("mosaic_" + std::string(region) + ".png")).string(), SyntheticGrid{}.render()));
    std::ofstream((dir / ("mosaic_" + std::string(region) + ".yaml")).string())
        << "region_id: " << region << "\num_per_pixel: 0.8\nframe_count: 10\nframes_seen: 12\n";
  }
  MosaicAccuracyResults results;
  ASSERT_TRUE(evaluate_saved_mosaics(dir.string(), 2.0, &results));
  ASSERT_EQ(results.scans.size(), 2U);
  EXPECT_EQ(results.scans[0].region_id, "a");
  for (const MosaicScan& scan : results.scans) {
    EXPECT_TRUE(scan.fitted) << scan.fit_message;
    EXPECT_EQ(scan.frames_used, 10);
  }
  EXPECT_LT(results.grid_rms_um, 5.0);
  EXPECT_NEAR(results.scans[1].centre_offset_um.norm(), 0.0, 2.0);  // the same image twice
  std::filesystem::remove_all(dir);
}

// The mosaic 3 % too small, centred on a hole: two lines of each family 500 grid um either
// side of the centre, at 500 / 1.03 um in the mosaic, and four holes 1000 grid um from it. With
// the scale fixed the lines are 500 (1 - 1/1.03) = 14.6 um off and those holes 29.1 um; pooled
// over ~150 segments and the holes' 10 coordinates (4 of them 29.1 um off), about 14.8 um. The
// free fit finds the scale and hides the error.
TEST(GridFit, AScaleErrorOfTheMosaicShowsInTheRigidFit) {
  SyntheticGrid grid;
  grid.scale = 1.03;
  grid.t_um = Eigen::Vector2d(500.0, 500.0);
  GridFit fit;
  ASSERT_TRUE(fit_grid(grid.render(), kUmPerPx, GridLayout{}, &fit));
  EXPECT_EQ(fit.lines_u, 2);
  EXPECT_EQ(fit.lines_v, 2);
  EXPECT_EQ(fit.holes, 5);
  EXPECT_NEAR(fit.rms_um, 14.8, 1.0);
  EXPECT_NEAR(fit.max_um, 29.1, 3.0);
  EXPECT_NEAR(fit.scale, 1.03, 0.003);
  EXPECT_LT(fit.free_rms_um, 4.0);
  EXPECT_NEAR(std::remainder(fit.rotation_deg - grid.rotation_deg, 90.0), 0.0, 0.3);
}

// The same mosaic at its true scale: the rigid fit is exact.
TEST(GridFit, TheSameMosaicAtItsTrueScaleFitsExactly) {
  SyntheticGrid grid;
  grid.t_um = Eigen::Vector2d(500.0, 500.0);
  GridFit fit;
  ASSERT_TRUE(fit_grid(grid.render(), kUmPerPx, GridLayout{}, &fit));
  EXPECT_EQ(fit.holes, 5);
  EXPECT_LT(fit.rms_um, 3.0);
  EXPECT_LT(fit.max_um, 10.0);
  EXPECT_NEAR(fit.scale, 1.0, 0.003);
}

// A 1.6 mm mosaic centred on a crossing sees one line of each family: its scale is not
// observed, so the region fails, saying why.
TEST(GridFit, OneLineOfAFamilyIsAnError) {
  SyntheticGrid grid;
  grid.t_um = Eigen::Vector2d::Zero();
  grid.size_px = 2000;
  grid.radius_um = 780.0;
  GridFit fit;
  const core::Status s = fit_grid(grid.render(), kUmPerPx, GridLayout{}, &fit);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("crosses 1 + 1 grid lines"), std::string::npos) << s.message();
  EXPECT_EQ(fit.lines_u, 1);
  EXPECT_EQ(fit.lines_v, 1);
}

// A 30 um sinusoidal warp of grid X along Y (period 400 um, too short for the similarity to
// absorb): the lines of constant X wave by up to 30 um (RMS 30/sqrt(2) = 21 um on them, 0.975
// of it after the 50 um segments), those of constant Y not at all; pooled, about 15 um.
TEST(GridFit, AKnownDistortionIsMeasured) {
  SyntheticGrid grid;
  grid.rotation_deg = 0.0;
  grid.distortion = [](const Eigen::Vector2d& q) { return Eigen::Vector2d(30.0 * std::sin(2.0 * kPi * q.y() / 400.0), 0.0); };
  GridFit fit;
  ASSERT_TRUE(fit_grid(grid.render(), kUmPerPx, GridLayout{}, &fit));
  EXPECT_GT(fit.rms_um, 10.0);
  EXPECT_LT(fit.rms_um, 21.0);
  EXPECT_GT(fit.max_um, 24.0);
  EXPECT_LT(fit.max_um, 34.0);
}

// The simulator's own grid texture (fibrous paper, soft edges, holes) as the mosaicker would
// see it at 0.8 um/px, rotated by 30 deg and offset: the fit is exact to a few micrometres.
TEST(GridFit, TheSimulatorsGridTextureFitsExactly) {
  sim::MicroTextureConfig config;
  config.kind = sim::TextureKind::grid;
  const sim::MicroTexture texture(config);
  sim::PixelToTissue map;
  const double a = 30.0 * kPi / 180.0;
  map.d_col_um = kUmPerPx * Eigen::Vector2d(std::cos(a), std::sin(a));
  map.d_row_um = kUmPerPx * Eigen::Vector2d(-std::sin(a), std::cos(a));
  map.origin_um = Eigen::Vector2d(3210.0, -1770.0);
  cv::Mat value;
  texture.render(map, cv::Size(2600, 2600), value);
  cv::Mat mosaic;
  value.convertTo(mosaic, CV_8U, 255.0);
  GridFit fit;
  ASSERT_TRUE(fit_grid(mosaic, kUmPerPx, GridLayout{}, &fit));
  EXPECT_GE(fit.lines_u + fit.lines_v, 3);
  EXPECT_LT(fit.rms_um, 4.0);
  EXPECT_LT(fit.max_um, 20.0);  // the paper's dark fibres touch the lines
  EXPECT_NEAR(fit.scale, 1.0, 0.005);
  EXPECT_NEAR(std::remainder(fit.rotation_deg - 30.0, 90.0), 0.0, 0.3);
}

TEST(GridFit, AnEmptyOrBlankMosaicIsAnError) {
  GridFit fit;
  EXPECT_FALSE(fit_grid(cv::Mat(), kUmPerPx, GridLayout{}, &fit));
  EXPECT_FALSE(fit_grid(cv::Mat(400, 400, CV_8U, cv::Scalar(200)), kUmPerPx, GridLayout{}, &fit));
}

TEST(RegisterMosaics, FindsTheOffsetOfTwoCrops) {
  SyntheticGrid grid;
  grid.radius_um = 1e9;  // imaged everywhere
  const cv::Mat image = grid.render();
  const cv::Mat a = image(cv::Rect(200, 300, 1400, 1300));
  const cv::Mat b = image(cv::Rect(200 + 60, 300 - 45, 1500, 1350));  // a different size, too
  Eigen::Vector2d offset;
  ASSERT_TRUE(register_mosaics(a, kUmPerPx, b, kUmPerPx, &offset));
  // b's centre in a's pixels: its top-left (60, -45) plus the half-size difference (50, 25).
  EXPECT_NEAR(offset.x(), kUmPerPx * (60 + 50), 2.0);
  EXPECT_NEAR(offset.y(), kUmPerPx * (-45 + 25), 2.0);
  EXPECT_FALSE(register_mosaics(cv::Mat(), kUmPerPx, b, kUmPerPx, &offset));
}

TEST(Repeatability, DeviationsAreFromTheMeanCentre) {
  MosaicAccuracyResults results;
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(0, 0, 7), Eigen::Vector3d(90, 0, 7), Eigen::Vector3d(0, 120, 7)}) {
    MosaicScan scan;
    scan.tracked = true;
    scan.track.imaged_centre_um = c;
    scan.centre_offset_um = Eigen::Vector2d(1000.0, 0.0);  // the image registration's: not used
    results.scans.push_back(scan);
  }
  MosaicScan untracked;  // no track fit: left out
  untracked.track.imaged_centre_um = Eigen::Vector3d(5000, 0, 0);
  results.scans.push_back(untracked);
  summarise_repeatability(&results);
  EXPECT_EQ(results.repeat_scans, 3);
  // Mean (30, 40): distances 50, sqrt(60^2 + 40^2), sqrt(30^2 + 80^2).
  EXPECT_NEAR(results.repeat_dev_um_mean, (50.0 + std::hypot(60.0, 40.0) + std::hypot(30.0, 80.0)) / 3.0, 1e-9);
  EXPECT_NEAR(results.repeat_dev_um_max, std::hypot(30.0, 80.0), 1e-9);
  EXPECT_NEAR(results.repeat_spread_um, 150.0, 1e-9);
}

// ---- the mosaic's track ----

/// A 1 mm square of true tip positions every 10 ms on a tilted plane, and the mosaicker's
/// positions of them: mirrored, rotated by 40 deg, offset, times `scale`; every 5th frame dark.
ScanRecord track_record(double scale) {
  ScanRecord record;
  Eigen::Isometry3d plane = Eigen::Isometry3d::Identity();
  plane.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1.0, 2.0, 0.0).normalized()).toRotationMatrix();
  plane.translation() = Eigen::Vector3d(0.01, -0.002, 0.07);
  record.planned_local.push_back(plane);
  const Eigen::Rotation2Dd rotation(40.0 * kPi / 180.0);
  for (int k = 0; k < 400; ++k) {
    const int row = k / 20;
    const int col = k % 20;
    const Eigen::Vector2d p_um(1000.0 * col / 19.0, 1000.0 * row / 19.0);
    const std::int64_t t = kT0 + 10'000'000LL * k;
    Eigen::Isometry3d tip = plane;
    tip.translation() = plane * Eigen::Vector3d(1e-6 * p_um.x(), 1e-6 * p_um.y(), 0.0);
    record.truth.push_back({t, tip});
    const Eigen::Vector2d m = scale * (rotation * Eigen::Vector2d(p_um.x(), -p_um.y())) + Eigen::Vector2d(-300.0, 80.0);
    ShiftSample shift;
    shift.stamp_ns = t;
    shift.x_um = m.x();
    shift.y_um = m.y();
    shift.valid = k % 5 != 0;
    record.shifts.push_back(shift);
  }
  return record;
}

TEST(TrackFit, AnExactMirroredTrackFits) {
  TrackFit fit;
  ASSERT_TRUE(fit_track(track_record(1.0), &fit));
  EXPECT_EQ(fit.shifts, 400);
  EXPECT_EQ(fit.valid, 320);
  EXPECT_EQ(fit.samples, 320);
  EXPECT_TRUE(fit.mirrored);
  EXPECT_LT(fit.rms_um, 1e-6);
  EXPECT_NEAR(fit.scale, 1.0, 1e-9);
}

// The valid frames cover columns 1-19 of the square (column 0 is dark in every row): the
// imaged centre is the middle of that rectangle's corners in the camera frame.
TEST(TrackFit, TheImagedCentreIsWhereTheValidFramesLieOnTheTissue) {
  const ScanRecord record = track_record(1.0);
  TrackFit fit;
  ASSERT_TRUE(fit_track(record, &fit));
  const Eigen::Isometry3d& plane = record.planned_local.front();
  Eigen::Vector3d low = Eigen::Vector3d::Constant(1e9);
  Eigen::Vector3d high = -low;
  for (const double x_um : {1000.0 / 19.0, 1000.0}) {
    for (const double y_um : {0.0, 1000.0}) {
      const Eigen::Vector3d corner_um = 1e6 * (plane * Eigen::Vector3d(1e-6 * x_um, 1e-6 * y_um, 0.0));
      low = low.cwiseMin(corner_um);
      high = high.cwiseMax(corner_um);
    }
  }
  EXPECT_LT((fit.imaged_centre_um - 0.5 * (low + high)).norm(), 1e-3);
}

// 3 % too large: the rigid fit leaves the error (0.03 x the points' RMS distance from
// their centroid, 0.03 x 429 um = 12.9 um); the free fit finds 1 / 1.03 and nothing left.
TEST(TrackFit, AScaleErrorShowsInTheRigidFit) {
  TrackFit fit;
  ASSERT_TRUE(fit_track(track_record(1.03), &fit));
  EXPECT_NEAR(fit.rms_um, 12.9, 1.0);
  EXPECT_NEAR(fit.scale, 1.0 / 1.03, 1e-6);
  EXPECT_LT(fit.free_rms_um, 1e-6);
}

// Truth every 10 ms on a 0.5 mm circle run at 785 um/s, frames midway between: the nearest
// truth sample would be 3.9 um off; interpolated it is within the chord's 0.02 um sagitta.
TEST(TrackFit, TheTruthIsInterpolatedBetweenItsSamples) {
  ScanRecord record;
  record.planned_local.push_back(Eigen::Isometry3d::Identity());
  auto at_um = [](double t_s) { return Eigen::Vector2d(500.0 * std::cos(kPi * t_s / 2.0), 500.0 * std::sin(kPi * t_s / 2.0)); };
  for (int k = 0; k < 400; ++k) {
    Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
    tip.translation().head<2>() = 1e-6 * at_um(0.01 * k);
    record.truth.push_back({kT0 + 10'000'000LL * k, tip});
    ShiftSample shift;
    shift.stamp_ns = kT0 + 10'000'000LL * k + 5'000'000;
    shift.x_um = at_um(0.01 * k + 0.005).x();
    shift.y_um = at_um(0.01 * k + 0.005).y();
    shift.valid = true;
    record.shifts.push_back(shift);
  }
  TrackFit fit;
  ASSERT_TRUE(fit_track(record, &fit));
  EXPECT_EQ(fit.samples, 399);  // the last frame is after the last truth sample
  EXPECT_FALSE(fit.mirrored);
  EXPECT_LT(fit.max_um, 0.05);
}

// Contact lost for 20 frames, the mosaic's position held meanwhile: every later frame is 300 um
// off (the truth moved on). The whole track shows it; each run in contact, fitted alone, is exact.
TEST(TrackFit, AJumpWhereContactWasLostIsSeparatedFromTheRuns) {
  ScanRecord record = track_record(1.0);
  for (std::size_t k = 0; k < record.shifts.size(); ++k) {
    record.shifts[k].valid = k < 200 || k >= 220;
    if (k >= 220) record.shifts[k].x_um += 300.0;
  }
  TrackFit fit;
  ASSERT_TRUE(fit_track(record, &fit));
  EXPECT_EQ(fit.valid, 380);
  EXPECT_GT(fit.rms_um, 100.0);  // about 150 um: half the frames 150 um either way
  EXPECT_EQ(fit.runs, 2);
  EXPECT_EQ(fit.run_samples, 379);  // the first frame has no truth before it
  EXPECT_LT(fit.run_rms_um, 1e-6);
}

TEST(TrackFit, TooFewValidFramesIsAnError) {
  ScanRecord record = track_record(1.0);
  for (ShiftSample& s : record.shifts) s.valid = false;
  TrackFit fit;
  EXPECT_FALSE(fit_track(record, &fit));
  EXPECT_FALSE(fit_track(ScanRecord{}, &fit));
}

// ---- patterns ----

constexpr double kSpeedMmS = 1.0;
constexpr std::int64_t kT0Ns = 5'000'000'000;

/// The planner's pattern at the origin, timed at 1 mm/s, as the executive's /servo/path.
ScanRecord planned_record(scan::Pattern pattern) {
  scan::LocalTrajectoryOptions plan;
  plan.pattern = pattern;
  plan.width_mm = 1.0;
  std::vector<scan::Waypoint> waypoints;
  EXPECT_TRUE(scan::plan_local_trajectory(Eigen::Isometry3d::Identity(), plan, &waypoints));
  ScanRecord record;
  record.region_id = "test";
  std::vector<std::int64_t> stamps;
  for (const scan::Waypoint& w : waypoints) {
    record.planned_local.push_back(w.pose);
    stamps.push_back(kT0Ns + static_cast<std::int64_t>(w.arc_length_m / (kSpeedMmS * 1e-3) * 1e9));
  }
  EXPECT_TRUE(record.local_path.set(stamps, record.planned_local));
  return record;
}

/// Truth every 10 ms along the desired path, off by `error_um(t)` along x; valid shifts at
/// every stamp for which `valid(t)` holds.
void add_truth(ScanRecord* record, const std::function<double(std::int64_t)>& error_um,
               const std::function<bool(std::int64_t)>& valid) {
  for (std::int64_t t = record->local_path.start_ns(); t <= record->local_path.end_ns(); t += 10'000'000) {
    Eigen::Isometry3d pose = record->local_path.sample(t).pose;
    pose.translation().x() += 1e-6 * error_um(t);
    record->truth.push_back({t, pose});
    ShiftSample shift;
    shift.stamp_ns = t;
    shift.valid = valid(t);
    record->shifts.push_back(shift);
  }
}

bool near_reversal(const std::vector<std::int64_t>& reversals, std::int64_t t, std::int64_t window_ns) {
  for (std::int64_t r : reversals) {
    if (std::llabs(t - r) <= window_ns) return true;
  }
  return false;
}

TEST(Patterns, TheRastersRowEndsAreItsReversalsAndTheSpiralHasNone) {
  const ScanRecord raster = planned_record(scan::Pattern::kRaster);
  int rows = 0;
  scan::LocalTrajectoryOptions plan;
  plan.width_mm = 1.0;
  rows = static_cast<int>(std::floor(plan.width_mm * 1e3 / plan.line_spacing_um)) + 1;
  const std::vector<std::int64_t> reversals = find_reversals(raster.local_path);
  EXPECT_GE(static_cast<int>(reversals.size()), rows - 2);
  EXPECT_LE(static_cast<int>(reversals.size()), rows);
  EXPECT_TRUE(find_reversals(planned_record(scan::Pattern::kSpiral).local_path).empty());
}

TEST(Patterns, BacklashAtTheReversalsIsSeparatedFromTheRest) {
  ScanRecord record = planned_record(scan::Pattern::kRaster);
  const std::vector<std::int64_t> reversals = find_reversals(record.local_path);
  ASSERT_FALSE(reversals.empty());
  // 40 um off within 0.1 s of a reversal, 5 um elsewhere.
  add_truth(&record, [&](std::int64_t t) { return near_reversal(reversals, t, 100'000'000) ? 40.0 : 5.0; },
            [](std::int64_t) { return true; });
  PatternMetrics m;
  ASSERT_TRUE(analyse_pattern(record, scan::RegionShape::kSquare, 1.0, PatternAnalysisOptions{}, &m));
  EXPECT_EQ(m.reversals, static_cast<int>(reversals.size()));
  EXPECT_NEAR(m.reversal_dev_um_max, 40.0, 0.01);
  // 0.2 s of every 0.3 s window at 40 um, the rest at 5: a mean of about 28 um.
  EXPECT_NEAR(m.reversal_dev_um_mean, 5.0 + 35.0 * 2.0 / 3.0, 2.0);
  EXPECT_NEAR(m.other_dev_um_mean, 5.0, 0.01);
  EXPECT_NEAR(m.other_dev_um_max, 5.0, 0.01);
  EXPECT_GE(m.coverage.covered_fraction, 0.99);
  EXPECT_EQ(m.coverage.gap_count, 0);
  EXPECT_GT(m.path_length_mm, 8.0);
  EXPECT_NEAR(m.local_time_s, m.path_length_mm / kSpeedMmS, 0.05);
  EXPECT_LE(m.revisit_time_s, 0.05);
  // A valid frame 2.5 s after the pattern: the executive went back to a gap for that long.
  ShiftSample late;
  late.stamp_ns = record.local_path.end_ns() + 2'500'000'000LL;
  late.valid = true;
  record.shifts.push_back(late);
  ASSERT_TRUE(analyse_pattern(record, scan::RegionShape::kSquare, 1.0, PatternAnalysisOptions{}, &m));
  EXPECT_NEAR(m.revisit_time_s, 2.5, 1e-9);
}

TEST(Patterns, CoverageCountsOnlyPositionsInContact) {
  ScanRecord record = planned_record(scan::Pattern::kSpiral);
  const std::int64_t lift = record.local_path.start_ns() + 4 * (record.local_path.end_ns() - record.local_path.start_ns()) / 10;
  // Contact lost after 40 % of the spiral's time: outside the last turn in contact nothing is
  // imaged. That turn's radius grows by a line spacing (120 um) to the last contact's, and the
  // view reaches 120 um beyond it: imaged out to last + 60 um on average, last at the least.
  add_truth(&record, [](std::int64_t) { return 0.0; }, [lift](std::int64_t t) { return t < lift; });
  PatternMetrics m;
  ASSERT_TRUE(analyse_pattern(record, scan::RegionShape::kDisc, 1.0, PatternAnalysisOptions{}, &m));
  EXPECT_EQ(m.reversals, 0);
  EXPECT_EQ(m.reversal_samples, 0);
  double last_um = 0.0;
  for (const StampedTip& tip : record.truth) {
    if (tip.stamp_ns < lift) last_um = std::max(last_um, 1e6 * tip.pose.translation().head<2>().norm());
  }
  ASSERT_LT(last_um, 400.0);
  EXPECT_NEAR(m.coverage.covered_fraction, (last_um + 60.0) * (last_um + 60.0) / (500.0 * 500.0), 0.04);
  EXPECT_EQ(m.coverage.gap_count, 1);
  EXPECT_NEAR(m.coverage.largest_gap_um, 500.0 - last_um, 20.0);
  EXPECT_LT(m.contact_samples, static_cast<int>(record.truth.size()) - 100);
}

TEST(Patterns, NoLocalPathIsAnError) {
  PatternMetrics m;
  EXPECT_FALSE(analyse_pattern(ScanRecord{}, scan::RegionShape::kDisc, 1.0, PatternAnalysisOptions{}, &m));
}

}  // namespace
}  // namespace endoscan::cli
