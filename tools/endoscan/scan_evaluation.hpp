#pragma once
/// @file scan_evaluation.hpp
/// `endoscan evaluate patterns` (spiral against raster: time, coverage from the true tip,
/// gaps, backlash at the raster's reversals) and `endoscan evaluate mosaic-accuracy` (the
/// mosaicked grid phantom against its true layout, and the repeatability of the mosaics'
/// centres). The analyses are DDS-free functions; evaluate_*() run the simulated system.

#include "scan_report.hpp"

#include "endoscan/core/status.hpp"
#include "endoscan/scan/coverage.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace endoscan::cli {

/// One pattern's numbers, all from the simulator's truth.
struct PatternMetrics {
  std::string pattern;
  std::string region_id;
  std::string final_state;
  std::string final_message;     ///< the executive's, e.g. why it stopped
  double local_time_s = 0.0;     ///< the timed local path's duration
  double revisit_time_s = 0.0;   ///< after it, until the region's last valid frame (the executive
                                 ///< going back to the gaps)
  double path_length_mm = 0.0;   ///< the planned local trajectory's length
  int contact_samples = 0;       ///< true tip positions at a valid /mosaic/shift
  scan::CoverageResult coverage; ///< of the region, from those positions
  int reversals = 0;             ///< direction reversals of the local path (raster row ends)
  int reversal_samples = 0;      ///< true tip samples within reversal_window_s of one
  double reversal_dev_um_mean = 0.0;  ///< in-plane |true - desired| there
  double reversal_dev_um_max = 0.0;
  int other_samples = 0;
  double other_dev_um_mean = 0.0;     ///< and elsewhere on the local path
  double other_dev_um_max = 0.0;
};

/// Reversal detection and the contact test (why: a valid shift means the probe touched).
struct PatternAnalysisOptions {
  double reversal_window_s = 0.15;  ///< +- around a reversal
  double contact_window_s = 0.02;   ///< a truth sample this close to a valid shift is in contact
  scan::CoverageOptions coverage;
};

/// Times (ns) where the in-plane motion of `path` reverses along its dominant axis: midway
/// between two straight runs (>= 5 equal steps, within 0.5 deg) mostly along that axis and of
/// opposite sign, i.e. a raster's row ends. A spiral turns at every step, so it has none.
std::vector<std::int64_t> find_reversals(const scan::TimedPath& path);

/// Fills `out` from a recorded scan. The region is centred on the planned local
/// trajectory's first pose (its tangent plane), `width_mm` across. Errors: no local path.
core::Status analyse_pattern(const ScanRecord& record, scan::RegionShape shape, double width_mm,
                             const PatternAnalysisOptions& options, PatternMetrics* out);

/// The printed grid's true layout (sim::GridConfig's, which the scenario does not change).
struct GridLayout {
  double pitch_um = 1000.0;
  double line_width_um = 100.0;
  double hole_diameter_um = 200.0;  ///< through-holes at the squares' centres; 0: none
};

/// The mosaic (centred, in its own um) against the grid's true layout. The reported error
/// (rms_um, max_um) is that of a rigid fit, rotation and translation with the scale fixed at 1:
/// the mosaic's scale is known (the mosaicker's um_per_pixel), so a mosaic too large or too
/// small is an error in micrometres on the tissue and must show, not be absorbed by the fit.
/// The free similarity's scale and RMS are kept beside it as a diagnostic of that scale error.
struct GridFit {
  double rotation_deg = 0.0;   ///< rigid fit, mosaic to grid
  Eigen::Vector2d translation_um = Eigen::Vector2d::Zero();
  int lines_u = 0;             ///< grid lines seen of each family (>= 300 um of each)
  int lines_v = 0;
  int features = 0;            ///< line-centre samples (50 um segments) in the fit
  int holes = 0;               ///< whole holes in the fit (each a 2-D feature)
  double rms_um = 0.0;         ///< rigid fit: the features' distances to their true lines (and
                               ///< the holes' x, y offsets from their true centres)
  double max_um = 0.0;
  double line_rms_um = 0.0;    ///< diagnostic: the rigid fit's RMS over the line samples only
  double hole_rms_um = 0.0;    ///< and over the holes' coordinates only (0: no hole)
  Eigen::Vector2d worst_xy_um = Eigen::Vector2d::Zero();  ///< the largest residual's feature,
                                                          ///< um from the image's centre
  bool worst_is_hole = false;
  /// Each whole hole found: its centroid (um from the image's centre) and its rigid-fit offset
  /// from its true centre (um), the holes' part of rms_um one by one.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> holes_xy_residual_um;
  double scale = 1.0;          ///< diagnostic: the free similarity's scale, grid um per mosaic um
  double free_rms_um = 0.0;    ///< diagnostic: that similarity's RMS (hides a scale error)
};

/// Detects the dark grid lines and holes in `mosaic` (8-bit, 0 = not imaged), finds their
/// orientation and phase from the known pitch, takes the lines' centres in 50 um segments and
/// the holes' centroids, and fits them to the true layout: a similarity by linear least squares
/// (diagnostic), then the rigid fit by Gauss-Newton from its rotation. Errors: an empty image,
/// no lines, or fewer than 2 lines of either family (one line per family leaves the scale
/// unobserved: a scale error would not show).
core::Status fit_grid(const cv::Mat& mosaic, double um_per_px, const GridLayout& layout, GridFit* out);

/// The centre of mosaic `b` relative to the centre of `a`, in um of `a`'s frame, by phase
/// correlation of same-size centre crops at a common resolution. Errors: empty images.
core::Status register_mosaics(const cv::Mat& a, double a_um_per_px, const cv::Mat& b, double b_um_per_px,
                              Eigen::Vector2d* offset_um);

/// The mosaicker's frame positions (/mosaic/shift x, y at the valid frames) against the true
/// tip on the local trajectory's start plane: where a broken mosaic went astray. The mosaic's
/// axes are the image's, so the fit allows a mirror; the error is rigid (scale 1), the free
/// scale a diagnostic, as for the grid.
struct TrackFit {
  int shifts = 0;           ///< /mosaic/shift messages of the region
  int valid = 0;            ///< of them valid (the rest dark, low texture or rejected)
  int samples = 0;          ///< valid ones between two true tip samples <= 50 ms away
  bool mirrored = false;
  double rms_um = 0.0;      ///< rigid fit
  double max_um = 0.0;
  double scale = 1.0;       ///< diagnostic: the free similarity's, truth um per mosaic um
  double free_rms_um = 0.0;
  int runs = 0;             ///< runs of >= 50 valid frames between invalid ones (in contact)
  int run_samples = 0;
  double run_rms_um = 0.0;  ///< each run fitted alone (rigid), pooled: the registration's own
                            ///< error, without the jumps where contact was lost
  /// Centre of the bounding box of the true tip over the valid frames, in the camera frame
  /// (um): where on the tissue the mosaic lies, whatever the mosaic's own coordinates.
  Eigen::Vector3d imaged_centre_um = Eigen::Vector3d::Zero();
};

/// Fits `record`'s valid mosaic positions to its true tip positions. Errors: no local path,
/// or fewer than 10 samples.
core::Status fit_track(const ScanRecord& record, TrackFit* out);

/// What both evaluations launch and where they scan.
struct ScanEvaluationOptions {
  std::string launch_file = "bringup/sim_one_box.yaml";
  std::string scenario_file;        ///< the sim's params (default: the launch's)
  std::vector<double> target_px = {330.0, 230.0};
  double width_mm = 1.5;
  int scans = 3;                    ///< mosaic-accuracy only
  double scan_timeout_s = 900.0;
  double ready_timeout_s = 900.0;
  std::string keep_dir;             ///< work here (kept) instead of a removed temporary folder
};

/// mosaic-accuracy's defaults: the grid phantom, a target on the reconstructed plate clear of
/// the probe, and 2 mm wide, so that the mosaic (2 mm + the 240 um view) crosses >= 2 lines of
/// each family of the 1 mm grid whatever its phase (line centres over >= 2 pitches) while the
/// grid is about square to the raster, as on the simulated plate (the fits found 88.8 deg).
ScanEvaluationOptions mosaic_accuracy_defaults();

struct PatternsResults {
  std::vector<PatternMetrics> patterns;  ///< spiral, raster
};

core::Status evaluate_patterns(const ScanEvaluationOptions& options, PatternsResults* out);
nlohmann::json patterns_json(const ScanEvaluationOptions& options, const PatternsResults& results);

struct MosaicScan {
  std::string region_id;
  std::string final_state;
  double um_per_px = 0.0;
  int frames_used = 0;              ///< the mosaicker's frame_count (dark frames are not used)
  int frames_seen = 0;
  Eigen::Vector2d imaged_mm = Eigen::Vector2d::Zero();  ///< the imaged area's bounding box
  GridFit fit;
  bool fitted = false;
  std::string fit_message;          ///< why not, when not fitted
  TrackFit track;
  bool tracked = false;
  /// Against the first mosaic by phase correlation of the images: a diagnostic only, since on
  /// the periodic grid it may land a whole pitch off (repeatability uses track.imaged_centre_um).
  Eigen::Vector2d centre_offset_um = Eigen::Vector2d::Zero();
};

struct MosaicAccuracyResults {
  std::vector<MosaicScan> scans;
  double grid_rms_um = 0.0;       ///< pooled over the fitted mosaics
  double grid_max_um = 0.0;
  int repeat_scans = 0;             ///< scans with a track fit, whose centres are compared
  double repeat_dev_um_mean = 0.0;  ///< |centre - mean centre| (true imaged centres)
  double repeat_dev_um_max = 0.0;
  double repeat_spread_um = 0.0;    ///< largest distance between two centres
};

core::Status evaluate_mosaic_accuracy(const ScanEvaluationOptions& options, MosaicAccuracyResults* out);
/// The region ids of the mosaic_<region>.png files in `mosaic_dir` (a mosaicker's save_dir),
/// sorted; empty when there are none or the folder cannot be read.
std::vector<std::string> saved_mosaic_regions(const std::string& mosaic_dir);
/// The grid fit of every mosaic_*.png (with its .yaml) already saved in `mosaic_dir`, without
/// scanning: no track, so no repeatability. `width_mm` only words the message of a failed fit.
core::Status evaluate_saved_mosaics(const std::string& mosaic_dir, double width_mm, MosaicAccuracyResults* out);
nlohmann::json mosaic_accuracy_json(const ScanEvaluationOptions& options, const MosaicAccuracyResults& results);

/// Repeatability: how far the tracked scans' imaged centres (`track.imaged_centre_um`) lie
/// from their mean; scans without a track fit are left out.
void summarise_repeatability(MosaicAccuracyResults* results);

}  // namespace endoscan::cli
