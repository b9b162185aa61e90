#pragma once
/// @file pattern_identifier.hpp
/// Step 2 of the marker tracker: which detected blob is which dot of the marker.

#include "endoscan/marker/marker.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace endoscan::marker {

/// Search and acceptance settings. Defaults: hypotheses from each blob's 4 nearest blobs
/// against each dot's 6 nearest dots; a hypothesis' dots must land within 0.3 of the
/// smallest dot spacing, then within 2 px of a planar pose fitted to them with a residual
/// sigma of at most 0.5 px (blob centroids are good to ~0.1 px; a misassigned blob bends the
/// fit far more); ink areas within a factor 1.6 of the pattern's median (the big dots have
/// 2.56 times the small ones' area); the marker 20-300 mm away, its face turned at most 70
/// degrees from the line of sight. An identification needs 5 supporting dots and must beat
/// every conflicting assignment by at least 1 (measured on synthetic views with dots removed
/// and clutter added: no wrong assignment in 56,000 trials, 93-100% identified).
struct PatternIdentifierOptions {
  int min_dots = 5;
  int image_neighbours = 4;
  int model_neighbours = 6;
  double coarse_tolerance = 0.3;     ///< fraction of the smallest dot spacing (affine stage)
  double inlier_tolerance_px = 2.0;  ///< distance to the fitted pose's projection
  double max_sigma_px = 0.5;         ///< residual sigma of the pose fit (RMS over 2N - 6 dof)
  double max_size_ratio = 1.6;       ///< ink area / predicted, against the pattern's median
  int ambiguity_margin = 1;          ///< support the best must have over any conflicting one
  double max_tilt_deg = 70.0;
  double min_distance_m = 0.02;
  double max_distance_m = 0.3;
  int max_candidates = 8;            ///< distinct hypotheses refined by a pose fit
};

/// What identify() concluded.
enum class IdentifyOutcome { kIdentified, kNoPattern, kTooFew, kAmbiguous };

/// The answer: correspondences point_index[i] <-> model_index[i] (sorted by model index), the
/// support of the best conflicting alternative, and the fit's residual sigma in ideal pixels.
/// Support = dots matched - unmatched blobs lying on the plate the fit implies (a white plate
/// shows only its own dots); score = support - runner_up_dots: how clearly it won.
struct Identification {
  IdentifyOutcome outcome = IdentifyOutcome::kNoPattern;
  std::string message;
  std::vector<int> point_index;
  std::vector<int> model_index;
  int runner_up_dots = 0;
  double sigma_px = 0.0;
  int score = 0;
  bool identified() const { return outcome == IdentifyOutcome::kIdentified; }
};

/// Assigns detected blobs to the marker's dots, exploiting the pattern's asymmetry and its
/// two dot sizes. Works on undistorted ("ideal") pixel coordinates, where the plate maps by a
/// homography: hypotheses pair a blob and two of its neighbours with a dot and two of its
/// neighbours (oriented as a face seen from the front, never mirrored), giving an affine map
/// that is checked for plausible scale and ink areas and scored by how many other dots it
/// lands on. The distinct hypotheses that conflict with those already refined are refined by
/// fitting a planar pose (IPPE) to their matches, dropping the worst match while the fit is
/// poor, re-projecting every dot and re-matching, until the matches settle. It refuses
/// (kAmbiguous) when a conflicting assignment, even an implausibly oblique one, is supported
/// nearly as well, and reports too few dots rather than guess. Immutable; thread-safe.
class PatternIdentifier {
 public:
  /// `K` is the camera matrix of the ideal pixels the points are given in.
  PatternIdentifier(const Marker& marker, const cv::Matx33d& K,
                    const PatternIdentifierOptions& options = {});

  /// `points_px`: blob centres, undistorted, in ideal pixels; `ink_area_px`: their sizes
  /// (DotBlob::ink_area_px), same order.
  Identification identify(const std::vector<cv::Point2d>& points_px,
                          const std::vector<double>& ink_area_px) const;

  const PatternIdentifierOptions& options() const { return options_; }

  /// model dot -> point index (or -1): one hypothesis' matches.
  using Assignment = std::vector<int>;
  struct Candidate {
    Assignment assignment;
    int dots = 0;
    double sigma_px = 0.0;
    bool facing = true;  ///< the fitted pose shows the face within max_tilt_deg
    int unexplained = 0; ///< unmatched blobs on the plate the pose implies
    int support() const { return dots - unexplained; }
  };

 private:
  struct Affine {
    cv::Matx22d L;
    cv::Vec2d t;
  };
  void build_model_triples();
  std::vector<Candidate> refine_distinct(const std::vector<cv::Point2d>& points,
                                         const std::vector<double>& ink,
                                         std::vector<Candidate>* coarse) const;
  void collect_hypotheses(const std::vector<cv::Point2d>& points, const std::vector<double>& ink,
                          std::vector<Candidate>* candidates) const;
  void try_seed(const std::vector<cv::Point2d>& points, const std::vector<double>& ink,
                const std::array<int, 3>& p, const std::array<int, 3>& m,
                std::vector<Candidate>* candidates) const;
  bool plausible_affine(const cv::Matx22d& L) const;
  Candidate coarse_match(const std::vector<cv::Point2d>& points, const std::vector<double>& ink,
                         const Affine& affine, double size_reference) const;
  bool refine(const std::vector<cv::Point2d>& points, const std::vector<double>& ink,
              Candidate* candidate) const;
  bool fit_pose(const std::vector<cv::Point2d>& points, const Assignment& assignment,
                cv::Vec3d* rvec, cv::Vec3d* tvec) const;
  Assignment match_to_pose(const std::vector<cv::Point2d>& points, const std::vector<double>& ink,
                           const cv::Vec3d& rvec, const cv::Vec3d& tvec) const;
  void drop_size_outliers(const std::vector<double>& size_ratio, Assignment* assignment) const;
  std::vector<double> residuals(const std::vector<cv::Point2d>& points,
                                const Assignment& assignment, const cv::Vec3d& rvec,
                                const cv::Vec3d& tvec) const;
  static bool drop_worst(const std::vector<double>& residual_px, Assignment* assignment);
  static double residual_sigma(const Assignment& assignment,
                               const std::vector<double>& residual_px);
  bool in_range(const cv::Vec3d& tvec) const;
  bool facing(const cv::Vec3d& rvec, const cv::Vec3d& tvec) const;
  Identification decide(std::vector<Candidate> refined) const;
  void classify(int dots, int unexplained, Identification* result) const;
  int unexplained(const std::vector<cv::Point2d>& points, const Assignment& assignment,
                  const cv::Vec3d& rvec, const cv::Vec3d& tvec) const;

  PatternIdentifierOptions options_;
  cv::Matx33d K_;
  std::vector<cv::Point2d> model_;             ///< dot centres in the plate, metres
  std::vector<double> model_area_m2_;
  std::vector<std::array<int, 3>> model_triples_;  ///< a dot, two neighbours, face-on order
  double min_spacing_m_ = 0.0;
  double half_width_m_ = 0.0;
  double half_height_m_ = 0.0;
  double max_scale_px_per_m_ = 0.0;  ///< affine scale limits from the distance range
  double min_scale_px_per_m_ = 0.0;
  double min_anisotropy_ = 0.0;      ///< smallest / largest singular value
  double min_cos_tilt_ = 0.0;
};

}  // namespace endoscan::marker
