#include "scan_evaluation.hpp"

#include "launched_system.hpp"
#include "scan_session.hpp"

#include "endoscan/core/host.hpp"

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

namespace endoscan::cli {
namespace {

constexpr double kUmPerM = 1e6;
constexpr double kNsPerS = 1e9;
constexpr double kPi = 3.14159265358979323846;
constexpr double kWorkUmPerPx = 4.0;   ///< the grid analysis' resolution: 25 px across a line
constexpr double kSegmentUm = 50.0;    ///< line-centre samples along a line
constexpr std::int64_t kTruthWindowNs = 50'000'000;  ///< interpolate the truth over gaps up to this

struct Stats {
  double sum = 0.0;
  double max = 0.0;
  int n = 0;
  void add(double v) {
    sum += v;
    max = std::max(max, v);
    ++n;
  }
  double mean() const { return n > 0 ? sum / n : 0.0; }
};

double wrap(double x, double period) { return x - period * std::round(x / period); }

// ---- patterns ---------------------------------------------------------------------------

std::vector<Eigen::Vector2d> in_plane_steps(const scan::TimedPath& path) {
  std::vector<Eigen::Vector2d> steps;
  const Eigen::Isometry3d to_plane = path.poses().front().inverse();
  for (std::size_t i = 1; i < path.poses().size(); ++i) {
    steps.emplace_back((to_plane * path.poses()[i].translation() - to_plane * path.poses()[i - 1].translation()).head<2>());
  }
  return steps;
}

// The axis most steps run along: the principal direction of the steps' outer products.
Eigen::Vector2d dominant_axis(const std::vector<Eigen::Vector2d>& steps) {
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector2d& s : steps) scatter += s * s.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(scatter);
  return solver.eigenvectors().col(1);
}

// A raster's rows are straight runs of equal steps; a spiral turns at every step (>= 1.5 deg
// per step at the default 20 um on a 1.5 mm spiral), so it has none.
constexpr std::size_t kMinRunSteps = 5;
constexpr double kStraightCos = 0.99996;  ///< cos(0.5 deg)

/// One past the last step of the straight run starting at `first`.
std::size_t straight_run_end(const std::vector<Eigen::Vector2d>& steps, std::size_t first) {
  std::size_t i = first;
  const double n0 = steps[first].norm();
  if (n0 <= 0.0) return first + 1;
  while (i < steps.size() && steps[i].norm() > 0.0 && steps[i].dot(steps[first]) / (steps[i].norm() * n0) > kStraightCos) ++i;
  return i;
}

bool in_contact(const std::vector<std::int64_t>& valid_ns, std::int64_t t_ns, std::int64_t window_ns) {
  const auto it = std::lower_bound(valid_ns.begin(), valid_ns.end(), t_ns - window_ns);
  return it != valid_ns.end() && *it <= t_ns + window_ns;
}

bool near_any(const std::vector<std::int64_t>& times_ns, std::int64_t t_ns, std::int64_t window_ns) {
  return in_contact(times_ns, t_ns, window_ns);
}

void add_coverage(const ScanRecord& record, scan::RegionShape shape, double width_mm,
                  const PatternAnalysisOptions& options, PatternMetrics* out, core::Status* status) {
  std::vector<std::int64_t> valid_ns;
  for (const ShiftSample& s : record.shifts) {
    if (s.valid) valid_ns.push_back(s.stamp_ns);
  }
  std::sort(valid_ns.begin(), valid_ns.end());
  const auto window_ns = static_cast<std::int64_t>(options.contact_window_s * kNsPerS);
  const Eigen::Isometry3d to_plane = record.planned_local.front().inverse();
  std::vector<Eigen::Vector2d> positions_m;
  for (const StampedTip& tip : record.truth) {
    if (in_contact(valid_ns, tip.stamp_ns, window_ns)) positions_m.emplace_back((to_plane * tip.pose.translation()).head<2>());
  }
  out->contact_samples = static_cast<int>(positions_m.size());
  *status = scan::compute_coverage(positions_m, shape, width_mm, options.coverage, &out->coverage);
}

void add_backlash(const ScanRecord& record, const PatternAnalysisOptions& options, PatternMetrics* out) {
  const std::vector<std::int64_t> reversals = find_reversals(record.local_path);
  out->reversals = static_cast<int>(reversals.size());
  const auto window_ns = static_cast<std::int64_t>(options.reversal_window_s * kNsPerS);
  Stats near;
  Stats other;
  for (const StampedTip& truth : record.truth) {
    if (truth.stamp_ns < record.local_path.start_ns() || truth.stamp_ns > record.local_path.end_ns()) continue;
    const Eigen::Isometry3d desired = record.local_path.sample(truth.stamp_ns).pose;
    const Eigen::Vector3d e = desired.linear().transpose() * (truth.pose.translation() - desired.translation());
    (near_any(reversals, truth.stamp_ns, window_ns) ? near : other).add(kUmPerM * e.head<2>().norm());
  }
  out->reversal_samples = near.n;
  out->reversal_dev_um_mean = near.mean();
  out->reversal_dev_um_max = near.max;
  out->other_samples = other.n;
  out->other_dev_um_mean = other.mean();
  out->other_dev_um_max = other.max;
}

// ---- grid -------------------------------------------------------------------------------

// Fewer lines of a family leave the scale along it unobserved (one line fits any scale), and a
// line clipped by the mosaic's edge to a few segments says little about it.
constexpr int kMinLinesPerFamily = 2;
constexpr int kMinSegmentsPerLine = 6;  ///< 300 um of a line

struct DarkPixels {
  std::vector<Eigen::Vector2d> xy_um;     ///< ink, centred on the image
  std::vector<Eigen::Vector2d> holes_um;  ///< the centroids of the whole holes, likewise
};

// A hole, and not a piece of one at the imaged area's edge or a blot of dark fibres: within
// 25 % of the disc's area, about as wide as high, and imaged all round (a hole clipped by the
// mosaic's edge by a tenth still passes the area test, its centroid 10 um off).
bool whole_hole(const cv::Mat& stats, const cv::Point2d& centroid, int i, const GridLayout& layout,
                const cv::Mat& imaged) {
  const double r_px = 0.5 * layout.hole_diameter_um / kWorkUmPerPx;
  const double area = stats.at<int>(i, cv::CC_STAT_AREA);
  const double w = stats.at<int>(i, cv::CC_STAT_WIDTH);
  const double h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
  if (std::abs(area / (kPi * r_px * r_px) - 1.0) >= 0.25 || std::abs(w / h - 1.0) >= 0.25) return false;
  const double ring_px = r_px + 12.0 / kWorkUmPerPx;
  constexpr int kRingPoints = 48;
  for (int k = 0; k < kRingPoints; ++k) {
    const double a = 2.0 * kPi * k / kRingPoints;
    const cv::Point p(static_cast<int>(std::lround(centroid.x + ring_px * std::cos(a))),
                      static_cast<int>(std::lround(centroid.y + ring_px * std::sin(a))));
    if (p.x < 0 || p.y < 0 || p.x >= imaged.cols || p.y >= imaged.rows || imaged.at<std::uint8_t>(p) == 0) return false;
  }
  return true;
}

// The holes (0.2 mm discs) are as dark as the ink but lie between the lines: drop every
// compact blob, which a line crossing the mosaic never is, keeping the whole holes' centroids.
void remove_holes(cv::Mat* ink, const GridLayout& layout, const cv::Mat& imaged, std::vector<cv::Point2d>* holes_px) {
  cv::Mat labels;
  cv::Mat stats;
  cv::Mat centroids;
  const int n = cv::connectedComponentsWithStats(*ink, labels, stats, centroids, 8, CV_32S);
  const int compact_px = static_cast<int>(300.0 / kWorkUmPerPx);
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_WIDTH) > compact_px || stats.at<int>(i, cv::CC_STAT_HEIGHT) > compact_px) continue;
    const cv::Point2d centroid(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    if (layout.hole_diameter_um > 0.0 && whole_hole(stats, centroid, i, layout, imaged)) holes_px->push_back(centroid);
    ink->setTo(0, labels == i);
  }
}

// Where the mosaic was imaged, at the work resolution: the holes are black too, so close them
// into the imaged area, then stay off its blended rim.
cv::Mat imaged_area(const cv::Mat& work) {
  const int hole_px = static_cast<int>(std::ceil(300.0 / kWorkUmPerPx)) | 1;
  // Beyond the border is not imaged (the default border would let the closing fill corners);
  // padded, so that the closing's erosion does not eat 150 um off the image's border either.
  cv::Mat padded;
  cv::copyMakeBorder(work > 0.5, padded, hole_px, hole_px, hole_px, hole_px, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::morphologyEx(padded, padded, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {hole_px, hole_px}));
  cv::Mat imaged = padded(cv::Rect(hole_px, hole_px, work.cols, work.rows)).clone();
  const int rim_px = static_cast<int>(std::ceil(30.0 / kWorkUmPerPx)) | 1;
  cv::erode(imaged, imaged, cv::getStructuringElement(cv::MORPH_ELLIPSE, {rim_px, rim_px}), cv::Point(-1, -1), 1,
            cv::BORDER_CONSTANT, cv::Scalar(0));
  return imaged;
}

cv::Mat work_image(const cv::Mat& mosaic, double um_per_px) {
  cv::Mat gray;
  if (mosaic.channels() == 3) {
    cv::cvtColor(mosaic, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = mosaic;
  }
  gray.convertTo(gray, CV_32F);
  const double f = um_per_px / kWorkUmPerPx;
  cv::Mat work;
  cv::resize(gray, work, cv::Size(), f, f, cv::INTER_AREA);
  return work;
}

// Ink and holes: well below the brightest paper nearby (paper >= 0.4, ink 0.04, hole 0).
DarkPixels dark_pixels(const cv::Mat& mosaic, double um_per_px, const GridLayout& layout) {
  const cv::Mat work = work_image(mosaic, um_per_px);
  cv::Mat paper;
  const int paper_px = static_cast<int>(std::ceil(250.0 / kWorkUmPerPx)) | 1;
  cv::dilate(work, paper, cv::getStructuringElement(cv::MORPH_ELLIPSE, {paper_px, paper_px}));
  const cv::Mat imaged = imaged_area(work);
  cv::Mat ink = (work <= 0.45 * paper) & imaged;
  std::vector<cv::Point2d> holes_px;
  remove_holes(&ink, layout, imaged, &holes_px);
  DarkPixels dark;
  const cv::Point2d centre(0.5 * (work.cols - 1), 0.5 * (work.rows - 1));
  for (int r = 0; r < work.rows; ++r) {
    for (int c = 0; c < work.cols; ++c) {
      if (ink.at<std::uint8_t>(r, c) != 0) dark.xy_um.emplace_back(kWorkUmPerPx * (c - centre.x), kWorkUmPerPx * (r - centre.y));
    }
  }
  for (const cv::Point2d& h : holes_px) dark.holes_um.emplace_back(kWorkUmPerPx * (h.x - centre.x), kWorkUmPerPx * (h.y - centre.y));
  return dark;
}

// The grid's orientation in [0, 90) deg and the lines' phases, by the strength of the pitch's
// Fourier component along both axes.
struct GridPhase {
  double theta_rad = 0.0;
  double u0_um = 0.0;
  double v0_um = 0.0;

  // Grid coordinates up to the fit: u along the lines of constant X, v of constant Y.
  Eigen::Vector2d uv(const Eigen::Vector2d& p) const {
    const double c = std::cos(theta_rad);
    const double s = std::sin(theta_rad);
    return {c * p.x() + s * p.y() - u0_um, -s * p.x() + c * p.y() - v0_um};
  }
};

GridPhase find_phase(const DarkPixels& dark, double pitch_um) {
  GridPhase best;
  double best_score = -1.0;
  const double k = 2.0 * kPi / pitch_um;
  const std::size_t stride = std::max<std::size_t>(1, dark.xy_um.size() / 20000);
  constexpr int kSteps = 360;  // 0.25 deg
  for (int step = 0; step < kSteps; ++step) {
    const double t = 0.5 * kPi * step / kSteps;
    std::complex<double> fu(0.0, 0.0);
    std::complex<double> fv(0.0, 0.0);
    for (std::size_t i = 0; i < dark.xy_um.size(); i += stride) {
      const Eigen::Vector2d& p = dark.xy_um[i];
      fu += std::polar(1.0, k * (std::cos(t) * p.x() + std::sin(t) * p.y()));
      fv += std::polar(1.0, k * (-std::sin(t) * p.x() + std::cos(t) * p.y()));
    }
    if (std::abs(fu) + std::abs(fv) <= best_score) continue;
    best_score = std::abs(fu) + std::abs(fv);
    best = {t, std::arg(fu) / k, std::arg(fv) / k};
  }
  return best;
}

// One constraint of the fit: grid X (u_family) or Y of the mosaic point xy_um is target_um. A
// line-centre sample (the centroid of one line's ink in a 50 um segment along it) is one; a
// hole's centroid is two, one of each family.
struct LineFeature {
  Eigen::Vector2d xy_um;
  bool u_family = true;  ///< a line of constant grid X (else constant Y)
  long index = 0;        ///< which line: X (or Y) = index * pitch; for a hole, its cell
  double target_um = 0.0;
  bool hole = false;
};

std::vector<LineFeature> line_features(const DarkPixels& dark, const GridPhase& phase, const GridLayout& layout) {
  struct Sum {
    Eigen::Vector2d xy = Eigen::Vector2d::Zero();
    int n = 0;
  };
  std::map<std::tuple<bool, long, long>, Sum> bins;
  for (const Eigen::Vector2d& p : dark.xy_um) {
    const Eigen::Vector2d uv = phase.uv(p);
    const double du = std::abs(wrap(uv.x(), layout.pitch_um));
    const double dv = std::abs(wrap(uv.y(), layout.pitch_um));
    // On one line only: the crossings belong to both, the holes to neither.
    const bool on_u = du < layout.line_width_um && dv > 1.5 * layout.line_width_um;
    const bool on_v = dv < layout.line_width_um && du > 1.5 * layout.line_width_um;
    if (!on_u && !on_v) continue;
    const long line = std::lround((on_u ? uv.x() : uv.y()) / layout.pitch_um);
    const auto along = static_cast<long>(std::floor((on_u ? uv.y() : uv.x()) / kSegmentUm));
    Sum& bin = bins[{on_u, line, along}];
    bin.xy += p;
    ++bin.n;
  }
  // A full segment holds line_width x segment of ink; partial ones (image edge) are biased, and
  // so is one the imaged area's edge cuts obliquely: keep those whose neighbours are full too.
  const double full = layout.line_width_um * kSegmentUm / (kWorkUmPerPx * kWorkUmPerPx);
  auto is_full = [&](bool u, long line, long along) {
    const auto it = bins.find({u, line, along});
    return it != bins.end() && it->second.n >= 0.6 * full;
  };
  std::vector<LineFeature> features;
  for (const auto& [key, sum] : bins) {
    const auto [u, line, along] = key;
    if (!is_full(u, line, along) || !is_full(u, line, along - 1) || !is_full(u, line, along + 1)) continue;
    features.push_back({sum.xy / sum.n, u, line, static_cast<double>(line) * layout.pitch_um, false});
  }
  return features;
}

// Without the short stubs of lines that the mosaic's edge clips.
std::vector<LineFeature> long_lines_only(const std::vector<LineFeature>& features) {
  std::map<std::pair<bool, long>, int> segments;
  for (const LineFeature& f : features) ++segments[{f.u_family, f.index}];
  std::vector<LineFeature> kept;
  for (const LineFeature& f : features) {
    if (segments[{f.u_family, f.index}] >= kMinSegmentsPerLine) kept.push_back(f);
  }
  return kept;
}

// Hole (i, j) is centred at ((i + 0.5) pitch, (j + 0.5) pitch).
void add_hole_features(const DarkPixels& dark, const GridPhase& phase, const GridLayout& layout,
                       std::vector<LineFeature>* features) {
  for (const Eigen::Vector2d& h : dark.holes_um) {
    const Eigen::Vector2d uv = phase.uv(h);
    const auto i = static_cast<long>(std::floor(uv.x() / layout.pitch_um));
    const auto j = static_cast<long>(std::floor(uv.y() / layout.pitch_um));
    features->push_back({h, true, i, (static_cast<double>(i) + 0.5) * layout.pitch_um, true});
    features->push_back({h, false, j, (static_cast<double>(j) + 0.5) * layout.pitch_um, true});
  }
}

// X = a x - b y + tx, Y = b x + a y + ty: linear in (a, b, tx, ty). Well posed with >= 2 lines
// of each family (checked before).
Eigen::Vector4d solve_similarity(const std::vector<LineFeature>& features) {
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  for (const LineFeature& f : features) {
    const double x = f.xy_um.x();
    const double y = f.xy_um.y();
    const Eigen::Vector4d row = f.u_family ? Eigen::Vector4d(x, -y, 1.0, 0.0) : Eigen::Vector4d(y, x, 0.0, 1.0);
    normal += row * row.transpose();
    rhs += row * f.target_um;
  }
  return normal.ldlt().solve(rhs);
}

// The similarity's parameters (a, b, tx, ty) of a rigid motion (scale 1).
Eigen::Vector4d rigid_params(double theta_rad, double tx_um, double ty_um) {
  return {std::cos(theta_rad), std::sin(theta_rad), tx_um, ty_um};
}

double residual_um(const LineFeature& f, const Eigen::Vector4d& p) {
  const double x = f.xy_um.x();
  const double y = f.xy_um.y();
  const double g = f.u_family ? p[0] * x - p[1] * y + p[2] : p[1] * x + p[0] * y + p[3];
  return g - f.target_um;
}

// Rotation and translation only, by Gauss-Newton on (theta, tx, ty) from the similarity's
// rotation (the residuals are linear in tx, ty and nearly so in theta: a few steps converge).
Eigen::Vector4d solve_rigid(const std::vector<LineFeature>& features, double theta0_rad) {
  Eigen::Vector3d q(theta0_rad, 0.0, 0.0);
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    const double c = std::cos(q[0]);
    const double s = std::sin(q[0]);
    for (const LineFeature& f : features) {
      const double x = f.xy_um.x();
      const double y = f.xy_um.y();
      const Eigen::Vector3d row = f.u_family ? Eigen::Vector3d(-s * x - c * y, 1.0, 0.0) : Eigen::Vector3d(c * x - s * y, 0.0, 1.0);
      normal += row * row.transpose();
      rhs -= row * residual_um(f, rigid_params(q[0], q[1], q[2]));
    }
    const Eigen::Vector3d step = normal.ldlt().solve(rhs);
    q += step;
    if (std::abs(step[0]) < 1e-12 && step.tail<2>().norm() < 1e-9) break;
  }
  return rigid_params(q[0], q[1], q[2]);
}

struct ResidualStats {
  double rms_um = 0.0;
  double max_um = 0.0;
  double line_rms_um = 0.0;  ///< over the line-centre samples only
  double hole_rms_um = 0.0;  ///< over the holes' coordinates only (0: no hole)
  Eigen::Vector2d worst_xy_um = Eigen::Vector2d::Zero();
  bool worst_is_hole = false;
};

ResidualStats residual_stats(const std::vector<LineFeature>& features, const Eigen::Vector4d& p) {
  double sum_sq[2] = {0.0, 0.0};
  int count[2] = {0, 0};
  ResidualStats stats;
  for (const LineFeature& f : features) {
    const double r = residual_um(f, p);
    sum_sq[f.hole ? 1 : 0] += r * r;
    ++count[f.hole ? 1 : 0];
    if (std::abs(r) <= stats.max_um) continue;
    stats.max_um = std::abs(r);
    stats.worst_xy_um = f.xy_um;
    stats.worst_is_hole = f.hole;
  }
  stats.rms_um = std::sqrt((sum_sq[0] + sum_sq[1]) / static_cast<double>(features.size()));
  stats.line_rms_um = count[0] > 0 ? std::sqrt(sum_sq[0] / count[0]) : 0.0;
  stats.hole_rms_um = count[1] > 0 ? std::sqrt(sum_sq[1] / count[1]) : 0.0;
  return stats;
}

// add_hole_features puts each hole's two coordinates side by side, X first.
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> hole_residuals(const std::vector<LineFeature>& features,
                                                                      const Eigen::Vector4d& p) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> holes;
  for (std::size_t i = 0; i + 1 < features.size(); ++i) {
    if (!features[i].hole || !features[i].u_family) continue;
    holes.emplace_back(features[i].xy_um, Eigen::Vector2d(residual_um(features[i], p), residual_um(features[i + 1], p)));
  }
  return holes;
}

int count_lines(const std::vector<LineFeature>& features, bool u_family) {
  std::vector<long> lines;
  for (const LineFeature& f : features) {
    if (f.u_family == u_family && !f.hole) lines.push_back(f.index);
  }
  std::sort(lines.begin(), lines.end());
  return static_cast<int>(std::unique(lines.begin(), lines.end()) - lines.begin());
}

cv::Mat to_gray_float(const cv::Mat& image, double um_per_px, double work_um_per_px) {
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = image;
  }
  gray.convertTo(gray, CV_32F);
  const double f = um_per_px / work_um_per_px;
  cv::resize(gray, gray, cv::Size(), f, f, cv::INTER_AREA);
  return gray;
}

cv::Mat centre_crop(const cv::Mat& image, cv::Size size) {
  const cv::Rect rect((image.cols - size.width) / 2, (image.rows - size.height) / 2, size.width, size.height);
  return image(rect).clone();
}

// ---- the mosaic's track ---------------------------------------------------------------

// The tip of `tips` (stamps `tips_ns`) at `t_ns` on the plane (um), linear between the samples
// either side when both are within window_ns (the truth and the pCLE frames are not sampled
// together: at 1 mm/s a nearest sample 5 ms off would be 5 um off); false if there are none.
bool tip_at(const std::vector<StampedTip>& tips, const std::vector<std::int64_t>& tips_ns, const Eigen::Isometry3d& to_plane,
            std::int64_t t_ns, std::int64_t window_ns, Eigen::Vector3d* out_um) {
  const auto it = std::lower_bound(tips_ns.begin(), tips_ns.end(), t_ns);
  if (it == tips_ns.end() || it == tips_ns.begin()) return false;
  const auto i = static_cast<std::size_t>(it - tips_ns.begin());
  const std::int64_t t0 = tips_ns[i - 1];
  const std::int64_t t1 = tips_ns[i];
  if (t_ns - t0 > window_ns || t1 - t_ns > window_ns) return false;
  const double f = t1 > t0 ? static_cast<double>(t_ns - t0) / static_cast<double>(t1 - t0) : 0.0;
  const Eigen::Vector3d p = (1.0 - f) * tips[i - 1].pose.translation() + f * tips[i].pose.translation();
  *out_um = kUmPerM * (to_plane * p);
  return true;
}

// from -> to as to = scale R(theta) from + t (2-D Procrustes: theta = atan2(sum p x q, sum p . q)
// of the centred points; the least-squares scale |(sum p . q, sum p x q)| / sum |p|^2).
struct Similarity2d {
  double scale = 1.0;
  double theta_rad = 0.0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
};

Similarity2d procrustes(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to, bool with_scale) {
  Eigen::Vector2d mf = Eigen::Vector2d::Zero();
  Eigen::Vector2d mt = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) {
    mf += from[i] / static_cast<double>(from.size());
    mt += to[i] / static_cast<double>(from.size());
  }
  double dot = 0.0;
  double cross = 0.0;
  double norm_sq = 0.0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector2d p = from[i] - mf;
    const Eigen::Vector2d q = to[i] - mt;
    dot += p.dot(q);
    cross += p.x() * q.y() - p.y() * q.x();
    norm_sq += p.squaredNorm();
  }
  Similarity2d s;
  s.theta_rad = std::atan2(cross, dot);
  s.scale = with_scale && norm_sq > 0.0 ? std::hypot(dot, cross) / norm_sq : 1.0;
  s.t = mt - s.scale * (Eigen::Rotation2Dd(s.theta_rad) * mf);
  return s;
}

ResidualStats point_residuals(const Similarity2d& s, const std::vector<Eigen::Vector2d>& from,
                              const std::vector<Eigen::Vector2d>& to) {
  ResidualStats stats;
  double sum_sq = 0.0;
  const Eigen::Rotation2Dd rotation(s.theta_rad);
  for (std::size_t i = 0; i < from.size(); ++i) {
    const double d = (s.scale * (rotation * from[i]) + s.t - to[i]).norm();
    sum_sq += d * d;
    stats.max_um = std::max(stats.max_um, d);
  }
  stats.rms_um = std::sqrt(sum_sq / static_cast<double>(from.size()));
  return stats;
}

// Rigid (scale 1) with and without mirroring the mosaic's y, the better kept; then the free
// similarity of that handedness.
void fit_points(std::vector<Eigen::Vector2d> mosaic_um, const std::vector<Eigen::Vector2d>& true_um, TrackFit* out) {
  const ResidualStats direct = point_residuals(procrustes(mosaic_um, true_um, false), mosaic_um, true_um);
  for (Eigen::Vector2d& m : mosaic_um) m.y() = -m.y();
  const ResidualStats mirrored = point_residuals(procrustes(mosaic_um, true_um, false), mosaic_um, true_um);
  out->mirrored = mirrored.rms_um < direct.rms_um;
  if (!out->mirrored) {
    for (Eigen::Vector2d& m : mosaic_um) m.y() = -m.y();
  }
  const ResidualStats& best = out->mirrored ? mirrored : direct;
  out->rms_um = best.rms_um;
  out->max_um = best.max_um;
  const Similarity2d similarity = procrustes(mosaic_um, true_um, true);
  out->scale = similarity.scale;
  out->free_rms_um = point_residuals(similarity, mosaic_um, true_um).rms_um;
}

std::vector<std::int64_t> stamps_of(const std::vector<StampedTip>& tips) {
  std::vector<std::int64_t> stamps_ns;
  stamps_ns.reserve(tips.size());
  for (const StampedTip& t : tips) stamps_ns.push_back(t.stamp_ns);
  return stamps_ns;
}

// ",x,y" on the plane (um), or ",," where `tips` has no sample near t_ns.
std::string plane_columns(const std::vector<StampedTip>& tips, const std::vector<std::int64_t>& tips_ns,
                          const Eigen::Isometry3d& to_plane, std::int64_t t_ns, std::int64_t window_ns) {
  Eigen::Vector3d p;
  if (!tip_at(tips, tips_ns, to_plane, t_ns, window_ns, &p)) return ",,";
  return "," + std::to_string(p.x()) + "," + std::to_string(p.y());
}

// Every /mosaic/shift beside the true tip at its stamp, and the filtered and the camera's
// estimates of it (on the start plane, um): where the mosaic went astray and what the
// estimates it could have been placed by said, for a look with any plotting tool.
void write_track_csv(const ScanRecord& record, const std::string& path) {
  constexpr std::int64_t kCameraWindowNs = 100'000'000;  // the marker's poses come at 25 Hz
  if (record.planned_local.empty()) return;
  const std::vector<std::int64_t> truth_ns = stamps_of(record.truth);
  const std::vector<std::int64_t> filtered_ns = stamps_of(record.filtered);
  const std::vector<std::int64_t> camera_ns = stamps_of(record.camera);
  const Eigen::Isometry3d to_plane = record.planned_local.front().inverse();
  std::ofstream out(path);
  out << "t_s,valid,ncc,mosaic_x_um,mosaic_y_um,true_x_um,true_y_um,filtered_x_um,filtered_y_um,camera_x_um,camera_y_um\n";
  const std::int64_t t0 = record.shifts.empty() ? 0 : record.shifts.front().stamp_ns;
  for (const ShiftSample& s : record.shifts) {
    Eigen::Vector3d p;
    if (!tip_at(record.truth, truth_ns, to_plane, s.stamp_ns, kTruthWindowNs, &p)) continue;
    out << static_cast<double>(s.stamp_ns - t0) / kNsPerS << ',' << (s.valid ? 1 : 0) << ',' << s.ncc << ',' << s.x_um
        << ',' << s.y_um << ',' << p.x() << ',' << p.y()
        << plane_columns(record.filtered, filtered_ns, to_plane, s.stamp_ns, kTruthWindowNs)
        << plane_columns(record.camera, camera_ns, to_plane, s.stamp_ns, kCameraWindowNs) << '\n';
  }
}

struct TrackPoints {
  std::vector<Eigen::Vector2d> mosaic_um;
  std::vector<Eigen::Vector2d> true_um;
  void add(const Eigen::Vector2d& m, const Eigen::Vector2d& p) {
    mosaic_um.push_back(m);
    true_um.push_back(p);
  }
};

// Each run of >= kMinRunFrames frames between two invalid ones fitted on its own (rigid, the
// handedness the better of both over all runs): the registration's accuracy while in contact,
// without the jumps at the gaps.
void fit_runs(const std::vector<TrackPoints>& runs, TrackFit* out) {
  constexpr std::size_t kMinRunFrames = 50;
  double best_sum_sq = -1.0;
  for (const bool mirror : {false, true}) {
    double sum_sq = 0.0;
    int n = 0;
    int count = 0;
    for (const TrackPoints& run : runs) {
      if (run.mosaic_um.size() < kMinRunFrames) continue;
      std::vector<Eigen::Vector2d> m = run.mosaic_um;
      if (mirror) {
        for (Eigen::Vector2d& v : m) v.y() = -v.y();
      }
      const ResidualStats r = point_residuals(procrustes(m, run.true_um, false), m, run.true_um);
      sum_sq += r.rms_um * r.rms_um * static_cast<double>(m.size());
      n += static_cast<int>(m.size());
      ++count;
    }
    if (best_sum_sq >= 0.0 && sum_sq >= best_sum_sq) continue;
    best_sum_sq = sum_sq;
    out->runs = count;
    out->run_samples = n;
    out->run_rms_um = n > 0 ? std::sqrt(sum_sq / n) : 0.0;
  }
}

// ---- running the system -------------------------------------------------------------------

std::string absolute(const std::string& path) { return std::filesystem::absolute(path).lexically_normal().string(); }

// `file` or `[file, file, ...]` (relative to `base`) with every file absolute.
std::string absolute_params(const std::filesystem::path& base, std::string value) {
  const bool list = !value.empty() && value.front() == '[';
  if (list) value = value.substr(1, value.find(']') - 1);
  std::string out;
  std::stringstream items(value);
  for (std::string item; std::getline(items, item, ',');) {
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    out += (out.empty() ? "" : ", ") + (base / item).lexically_normal().string();
  }
  return list ? "[" + out + "]" : out;
}

// The launch file with every params path absolute (it is written elsewhere), the sim's params
// replaced by the scenario when one is given, and the pCLE frame server on a port of its own:
// the scenarios' fixed 7100 would join (or refuse) another launch on this machine.
core::Status write_launch(const ScanEvaluationOptions& options, const std::string& dir, std::string* path) {
  std::ifstream in(options.launch_file);
  if (!in) return core::Status::error("cannot read the launch file '" + options.launch_file + "'");
  const std::filesystem::path base = std::filesystem::absolute(options.launch_file).parent_path();
  std::random_device device;
  const std::string port = std::to_string(std::uniform_int_distribution<int>(17100, 24999)(device));
  const std::map<std::string, std::string> extra = {{"sim", "{pcle.port: " + port + "}"},
                                                    {"pcle_bridge", "{port: " + port + "}"}};
  std::ostringstream text;
  std::string component;
  for (std::string line; std::getline(in, line);) {
    const std::size_t name_at = line.find("component: ");
    if (name_at != std::string::npos) component = line.substr(name_at + 11);
    const std::size_t at = line.find("params: ");
    if (at != std::string::npos && line.find('{') == std::string::npos) {
      const bool sim = component == "sim" && !options.scenario_file.empty();
      line = line.substr(0, at) + "params: " + (sim ? absolute(options.scenario_file) : absolute_params(base, line.substr(at + 8)));
      if (extra.count(component) != 0) line += "\n" + line.substr(0, at) + "parameters: " + extra.at(component);
    }
    text << line << '\n';
  }
  *path = dir + "/launch.yaml";
  std::ofstream out(*path);
  out << text.str();
  return out ? core::Status::ok() : core::Status::error("cannot write " + *path);
}

struct WorkDir {
  std::string path;
  bool remove = false;
  int shutdown_hook = 0;  ///< removes a temporary folder on Ctrl-C too (after the launch stopped)
  WorkDir() = default;
  WorkDir(const WorkDir&) = delete;
  WorkDir& operator=(const WorkDir&) = delete;
  ~WorkDir() {
    if (shutdown_hook != 0) core::remove_shutdown_hook(shutdown_hook);
    std::error_code ec;
    if (remove) std::filesystem::remove_all(path, ec);
  }
};

core::Status make_work_dir(const ScanEvaluationOptions& options, WorkDir* dir) {
  if (!options.keep_dir.empty()) {
    dir->path = absolute(options.keep_dir);
    std::error_code ec;
    std::filesystem::create_directories(dir->path, ec);
    return ec ? core::Status::error("cannot create " + dir->path + ": " + ec.message()) : core::Status::ok();
  }
  std::string pattern = (std::filesystem::temp_directory_path() / "endoscan_evaluate_XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) return core::Status::error("cannot create a temporary directory");
  dir->path = pattern;
  dir->remove = true;
  dir->shutdown_hook = core::add_shutdown_hook([path = dir->path] {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  });
  return core::Status::ok();
}

// One region scanned to the end; its record (final_state empty if it never finished).
core::Status scan_region(const ScanEvaluationOptions& options, const std::string& pattern, const std::string& region,
                         ScanRecord* record) {
  ScanArgs args;
  args.record = true;
  args.target_px = options.target_px;
  args.pattern = pattern;
  args.width_mm = options.width_mm;
  args.region_id = region;
  args.timeout_s = options.scan_timeout_s;
  args.ready_timeout_s = options.ready_timeout_s;
  ScanSession session(args);
  core::Status s = session.open();
  if (s) s = session.send_request();
  if (!s) return s;
  std::fprintf(stderr, "region %s (%s) requested\n", region.c_str(), pattern.c_str());
  const int rc = session.follow();
  *record = session.record();
  if (rc == 2) return core::Status::error("region " + region + " did not finish within --scan-timeout");
  return core::Status::ok();
}

core::Status start_system(const ScanEvaluationOptions& options, const WorkDir& dir, LaunchedSystem* system) {
  std::string launch;
  core::Status s = write_launch(options, dir.path, &launch);
  if (s) s = system->start(launch, dir.path);
  // A bad launch file or parameter fails within a second or two: say so instead of waiting.
  if (s) std::this_thread::sleep_for(std::chrono::seconds(3));
  if (s && !system->running()) s = core::Status::error("the launch exited at once; see " + system->log_path());
  if (s) std::fprintf(stderr, "launched %s on ROS_DOMAIN_ID %d (pid %d, log %s)\n", launch.c_str(), system->domain_id(),
                      static_cast<int>(system->pid()), system->log_path().c_str());
  return s;
}

// A number from the mosaicker's flat `key: value` YAML beside the PNG (0 if absent).
double read_yaml_number(const std::string& yaml_path, const std::string& key) {
  std::ifstream in(yaml_path);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1));
  }
  return 0.0;
}

// The imaged (non-zero) pixels' bounding box: a raster `width` wide should give about width +
// the view (240 um) square; much more means the mosaic's frame positions went astray.
Eigen::Vector2d imaged_extent_mm(const cv::Mat& mosaic, double um_per_px) {
  std::vector<cv::Point> nonzero;
  cv::findNonZero(mosaic, nonzero);
  if (nonzero.empty()) return Eigen::Vector2d::Zero();
  const cv::Rect box = cv::boundingRect(nonzero);
  return 1e-3 * um_per_px * Eigen::Vector2d(box.width, box.height);
}

nlohmann::json holes_json(const GridFit& f) {
  nlohmann::json holes = nlohmann::json::array();
  for (const auto& [xy, residual] : f.holes_xy_residual_um) {
    holes.push_back({{"x_um", xy.x()}, {"y_um", xy.y()}, {"residual_um", {residual.x(), residual.y()}}});
  }
  return holes;
}

nlohmann::json fit_json(const GridFit& f) {
  return {{"rms_um", f.rms_um},
          {"max_um", f.max_um},
          {"line_rms_um", f.line_rms_um},
          {"hole_rms_um", f.hole_rms_um},
          // Where the largest residual is: um from the mosaic image's centre, x right, y down.
          {"worst", {{"x_um", f.worst_xy_um.x()}, {"y_um", f.worst_xy_um.y()}, {"hole", f.worst_is_hole}}},
          {"features", f.features},
          {"holes", f.holes},
          {"hole_list", holes_json(f)},
          {"lines_u", f.lines_u},
          {"lines_v", f.lines_v},
          {"rotation_deg", f.rotation_deg},
          // Diagnostic: the similarity with its scale free; the mosaic's size against the truth.
          {"free_fit", {{"scale", f.scale}, {"rms_um", f.free_rms_um}, {"size_error_percent", 100.0 * (1.0 / f.scale - 1.0)}}}};
}

nlohmann::json track_json(const TrackFit& f) {
  return {{"shifts", f.shifts},
          {"valid", f.valid},
          {"samples", f.samples},
          {"mirrored", f.mirrored},
          {"rms_um", f.rms_um},
          {"max_um", f.max_um},
          {"free_fit", {{"scale", f.scale}, {"rms_um", f.free_rms_um}}},
          {"in_contact_runs", {{"runs", f.runs}, {"samples", f.run_samples}, {"rms_um", f.run_rms_um}}}};
}

void read_mosaic_info(const std::string& yaml_path, MosaicScan* scan) {
  scan->um_per_px = read_yaml_number(yaml_path, "um_per_pixel");
  scan->frames_used = static_cast<int>(read_yaml_number(yaml_path, "frame_count"));
  scan->frames_seen = static_cast<int>(read_yaml_number(yaml_path, "frames_seen"));
}

// A failed fit says how large the mosaic came out against the raster's width + the view: much
// larger means its frames were misplaced (lines broken apart), not that the scan was too small.
void fit_mosaic(const cv::Mat& mosaic, const std::string& stem, const GridLayout& layout, double width_mm,
                MosaicScan* scan) {
  scan->imaged_mm = imaged_extent_mm(mosaic, scan->um_per_px);
  if (core::Status s = fit_grid(mosaic, scan->um_per_px, layout, &scan->fit); !s) {
    char extent[160];
    std::snprintf(extent, sizeof extent, " (imaged %.2f x %.2f mm for a %.2f mm raster + the view, %d of %d frames used)",
                  scan->imaged_mm.x(), scan->imaged_mm.y(), width_mm, scan->frames_used, scan->frames_seen);
    scan->fit_message = s.message() + extent;
    std::fprintf(stderr, "warning: %s: %s\n", stem.c_str(), scan->fit_message.c_str());
  } else {
    scan->fitted = true;
  }
}

// Reads, fits and registers the saved mosaics against the first one that was read.
void analyse_mosaics(const std::string& mosaic_dir, const GridLayout& layout, double width_mm, MosaicAccuracyResults* out) {
  cv::Mat first;
  double first_um = 0.0;
  for (MosaicScan& scan : out->scans) {
    const std::string stem = mosaic_dir + "/mosaic_" + scan.region_id;
    const cv::Mat mosaic = cv::imread(stem + ".png", cv::IMREAD_GRAYSCALE);
    read_mosaic_info(stem + ".yaml", &scan);
    if (mosaic.empty() || scan.um_per_px <= 0.0) {
      scan.fit_message = "no mosaic " + stem + ".png (or its .yaml)";
      std::fprintf(stderr, "warning: %s\n", scan.fit_message.c_str());
      continue;
    }
    fit_mosaic(mosaic, stem, layout, width_mm, &scan);
    if (first.empty()) {
      first = mosaic;
      first_um = scan.um_per_px;
    } else if (core::Status s = register_mosaics(first, first_um, mosaic, scan.um_per_px, &scan.centre_offset_um); !s) {
      std::fprintf(stderr, "warning: %s: %s\n", stem.c_str(), s.message().c_str());
    }
  }
}

}  // namespace

std::vector<std::int64_t> find_reversals(const scan::TimedPath& path) {
  std::vector<std::int64_t> reversals;
  if (path.size() < 3) return reversals;
  const std::vector<Eigen::Vector2d> steps = in_plane_steps(path);
  const Eigen::Vector2d axis = dominant_axis(steps);
  int last_sign = 0;
  std::size_t last_end = 0;  // the step after the last straight run
  for (std::size_t i = 0; i < steps.size();) {
    const std::size_t end = straight_run_end(steps, i);
    const double along = steps[i].dot(axis);
    if (end - i < kMinRunSteps || std::abs(along) < 0.7 * steps[i].norm()) {
      i = std::max(end, i + 1);
      continue;
    }
    const int sign = along > 0.0 ? 1 : -1;
    // Between the end of the previous row and the start of this one.
    if (last_sign != 0 && sign != last_sign) reversals.push_back((path.stamps_ns()[last_end] + path.stamps_ns()[i]) / 2);
    last_sign = sign;
    last_end = end;
    i = end;
  }
  return reversals;
}

core::Status analyse_pattern(const ScanRecord& record, scan::RegionShape shape, double width_mm,
                             const PatternAnalysisOptions& options, PatternMetrics* out) {
  if (record.local_path.empty() || record.planned_local.empty()) {
    return core::Status::error("region " + record.region_id + ": no local path was recorded");
  }
  out->region_id = record.region_id;
  out->final_state = record.final_state;
  out->final_message = record.final_message;
  out->local_time_s = static_cast<double>(record.local_path.end_ns() - record.local_path.start_ns()) / kNsPerS;
  out->revisit_time_s = 0.0;
  for (const ShiftSample& shift : record.shifts) {
    if (!shift.valid) continue;
    out->revisit_time_s =
        std::max(out->revisit_time_s, static_cast<double>(shift.stamp_ns - record.local_path.end_ns()) / kNsPerS);
  }
  out->path_length_mm = 0.0;
  for (std::size_t i = 1; i < record.planned_local.size(); ++i) {
    out->path_length_mm +=
        1e3 * (record.planned_local[i].translation() - record.planned_local[i - 1].translation()).norm();
  }
  core::Status s;
  add_coverage(record, shape, width_mm, options, out, &s);
  if (!s) return s;
  add_backlash(record, options, out);
  return core::Status::ok();
}

core::Status fit_grid(const cv::Mat& mosaic, double um_per_px, const GridLayout& layout, GridFit* out) {
  if (mosaic.empty() || !(um_per_px > 0.0)) return core::Status::error("fit_grid: an empty mosaic or bad scale");
  const DarkPixels dark = dark_pixels(mosaic, um_per_px, layout);
  if (dark.xy_um.size() < 100) return core::Status::error("fit_grid: no grid lines in the mosaic");
  const GridPhase phase = find_phase(dark, layout.pitch_um);
  std::vector<LineFeature> features = long_lines_only(line_features(dark, phase, layout));
  out->lines_u = count_lines(features, true);
  out->lines_v = count_lines(features, false);
  if (out->lines_u < kMinLinesPerFamily || out->lines_v < kMinLinesPerFamily) {
    return core::Status::error("fit_grid: the mosaic crosses " + std::to_string(out->lines_u) + " + " +
                               std::to_string(out->lines_v) + " grid lines (>= 300 um each); the fit needs >= " +
                               std::to_string(kMinLinesPerFamily) +
                               " of each family to see the mosaic's scale (a raster >= 2 pitches wide crosses 2)");
  }
  out->features = static_cast<int>(features.size());
  add_hole_features(dark, phase, layout, &features);
  out->holes = static_cast<int>(dark.holes_um.size());
  const Eigen::Vector4d similarity = solve_similarity(features);
  const Eigen::Vector4d rigid = solve_rigid(features, std::atan2(similarity[1], similarity[0]));
  const ResidualStats rigid_stats = residual_stats(features, rigid);
  out->rms_um = rigid_stats.rms_um;
  out->max_um = rigid_stats.max_um;
  out->line_rms_um = rigid_stats.line_rms_um;
  out->hole_rms_um = rigid_stats.hole_rms_um;
  out->worst_xy_um = rigid_stats.worst_xy_um;
  out->worst_is_hole = rigid_stats.worst_is_hole;
  out->holes_xy_residual_um = hole_residuals(features, rigid);
  out->rotation_deg = std::atan2(rigid[1], rigid[0]) * 180.0 / kPi;
  out->translation_um = rigid.tail<2>();
  out->scale = std::hypot(similarity[0], similarity[1]);
  out->free_rms_um = residual_stats(features, similarity).rms_um;
  return core::Status::ok();
}

core::Status register_mosaics(const cv::Mat& a, double a_um_per_px, const cv::Mat& b, double b_um_per_px,
                              Eigen::Vector2d* offset_um) {
  if (a.empty() || b.empty()) return core::Status::error("register_mosaics: an empty mosaic");
  const double work_um = std::max(a_um_per_px, b_um_per_px);
  const cv::Mat ga = to_gray_float(a, a_um_per_px, work_um);
  const cv::Mat gb = to_gray_float(b, b_um_per_px, work_um);
  const cv::Size size(std::min(ga.cols, gb.cols) & ~1, std::min(ga.rows, gb.rows) & ~1);
  if (size.width < 16 || size.height < 16) return core::Status::error("register_mosaics: mosaics too small");
  cv::Mat window;
  cv::createHanningWindow(window, size, CV_32F);
  // b's content at p + shift is a's at p, so b's centre sits at -shift in a's frame.
  const cv::Point2d shift = cv::phaseCorrelate(centre_crop(ga, size), centre_crop(gb, size), window);
  *offset_um = -work_um * Eigen::Vector2d(shift.x, shift.y);
  return core::Status::ok();
}

core::Status fit_track(const ScanRecord& record, TrackFit* out) {
  if (record.planned_local.empty()) return core::Status::error("fit_track: no local path was recorded");
  const std::vector<std::int64_t> truth_ns = stamps_of(record.truth);
  const Eigen::Isometry3d to_plane = record.planned_local.front().inverse();
  TrackPoints all;
  std::vector<TrackPoints> runs(1);
  Eigen::AlignedBox3d imaged_um;
  out->shifts = static_cast<int>(record.shifts.size());
  out->valid = 0;
  for (const ShiftSample& s : record.shifts) {
    if (!s.valid) {
      if (!runs.back().mosaic_um.empty()) runs.emplace_back();  // contact lost: a new run
      continue;
    }
    ++out->valid;
    Eigen::Vector3d in_camera_um;
    if (!tip_at(record.truth, truth_ns, Eigen::Isometry3d::Identity(), s.stamp_ns, kTruthWindowNs, &in_camera_um)) continue;
    const Eigen::Vector3d p = kUmPerM * (to_plane * (in_camera_um / kUmPerM));
    all.add({s.x_um, s.y_um}, p.head<2>());
    runs.back().add({s.x_um, s.y_um}, p.head<2>());
    imaged_um.extend(in_camera_um);
  }
  out->samples = static_cast<int>(all.mosaic_um.size());
  if (!imaged_um.isEmpty()) out->imaged_centre_um = imaged_um.center();
  if (out->samples < 10) return core::Status::error("fit_track: fewer than 10 valid frames with a true tip");
  fit_points(all.mosaic_um, all.true_um, out);
  fit_runs(runs, out);
  return core::Status::ok();
}

void summarise_repeatability(MosaicAccuracyResults* results) {
  std::vector<Eigen::Vector3d> centres;
  for (const MosaicScan& s : results->scans) {
    if (s.tracked) centres.push_back(s.track.imaged_centre_um);
  }
  results->repeat_scans = static_cast<int>(centres.size());
  if (centres.empty()) return;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& c : centres) mean += c / static_cast<double>(centres.size());
  Stats dev;
  results->repeat_spread_um = 0.0;
  for (const Eigen::Vector3d& c : centres) {
    dev.add((c - mean).norm());
    for (const Eigen::Vector3d& d : centres) results->repeat_spread_um = std::max(results->repeat_spread_um, (c - d).norm());
  }
  results->repeat_dev_um_mean = dev.mean();
  results->repeat_dev_um_max = dev.max;
}

ScanEvaluationOptions mosaic_accuracy_defaults() {
  ScanEvaluationOptions options;
  options.scenario_file = "config/sim/grid_phantom.yaml";
  options.target_px = {470.0, 260.0};  // on the reconstructed plate, clear of the probe
  options.width_mm = 2.0;
  return options;
}

core::Status evaluate_patterns(const ScanEvaluationOptions& options, PatternsResults* out) {
  WorkDir dir;
  LaunchedSystem system;
  core::Status s = make_work_dir(options, &dir);
  if (s) s = start_system(options, dir, &system);
  if (!s) return s;
  const PatternAnalysisOptions analysis;
  for (const char* pattern : {"spiral", "raster"}) {
    ScanRecord record;
    if (s = scan_region(options, pattern, std::string("eval_") + pattern, &record); !s) break;
    PatternMetrics metrics;
    metrics.pattern = pattern;
    const auto shape = std::string(pattern) == "raster" ? scan::RegionShape::kSquare : scan::RegionShape::kDisc;
    if (s = analyse_pattern(record, shape, options.width_mm, analysis, &metrics); !s) break;
    out->patterns.push_back(metrics);
  }
  system.stop();
  return s;
}

// Pooled over the fitted mosaics, each weighted by its features.
core::Status pool_grid_fits(MosaicAccuracyResults* out) {
  Stats sq;
  int features = 0;
  for (const MosaicScan& scan : out->scans) {
    if (!scan.fitted) continue;
    sq.add(scan.fit.rms_um * scan.fit.rms_um * scan.fit.features);
    features += scan.fit.features;
    out->grid_max_um = std::max(out->grid_max_um, scan.fit.max_um);
  }
  out->grid_rms_um = features > 0 ? std::sqrt(sq.sum / features) : 0.0;
  summarise_repeatability(out);
  if (features > 0) return core::Status::ok();
  std::string why;
  for (const MosaicScan& scan : out->scans) why += "; " + scan.region_id + ": " + scan.fit_message;
  return core::Status::error("no mosaic could be fitted to the grid" + why);
}

core::Status evaluate_mosaic_accuracy(const ScanEvaluationOptions& options, MosaicAccuracyResults* out) {
  WorkDir dir;
  LaunchedSystem system;
  core::Status s = make_work_dir(options, &dir);
  if (s) s = start_system(options, dir, &system);
  if (!s) return s;
  for (int i = 1; i <= options.scans && s; ++i) {
    MosaicScan scan;
    scan.region_id = "grid_" + std::to_string(i);
    ScanRecord record;
    s = scan_region(options, "raster", scan.region_id, &record);
    scan.final_state = record.final_state;
    write_track_csv(record, dir.path + "/track_" + scan.region_id + ".csv");
    if (core::Status t = fit_track(record, &scan.track); !t) {
      std::fprintf(stderr, "warning: %s: %s\n", scan.region_id.c_str(), t.message().c_str());
    } else {
      scan.tracked = true;
      const TrackFit& f = scan.track;
      std::fprintf(stderr, "%s: mosaic track against the true tip: %d of %d frames valid, RMS %.1f um (max %.1f), "
                   "free scale %.4f (RMS %.1f um); %d runs in contact (%d frames), each fitted alone: RMS %.1f um\n",
                   scan.region_id.c_str(), f.valid, f.shifts, f.rms_um, f.max_um, f.scale, f.free_rms_um, f.runs,
                   f.run_samples, f.run_rms_um);
    }
    out->scans.push_back(scan);
  }
  system.stop();  // the mosaicker saves the last region on the way down
  if (!s) return s;
  analyse_mosaics(dir.path + "/out/mosaics", GridLayout{}, options.width_mm, out);
  return pool_grid_fits(out);
}

std::vector<std::string> saved_mosaic_regions(const std::string& mosaic_dir) {
  std::error_code ec;
  std::vector<std::string> regions;
  for (const auto& entry : std::filesystem::directory_iterator(mosaic_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("mosaic_", 0) == 0 && entry.path().extension() == ".png") regions.push_back(entry.path().stem().string().substr(7));
  }
  std::sort(regions.begin(), regions.end());
  return regions;
}

core::Status evaluate_saved_mosaics(const std::string& mosaic_dir, double width_mm, MosaicAccuracyResults* out) {
  const std::vector<std::string> regions = saved_mosaic_regions(mosaic_dir);
  if (regions.empty()) return core::Status::error("no mosaic_*.png in '" + mosaic_dir + "': pass the mosaicker's save_dir");
  for (const std::string& region : regions) {
    MosaicScan scan;
    scan.region_id = region;
    scan.final_state = "saved";
    out->scans.push_back(scan);
  }
  analyse_mosaics(mosaic_dir, GridLayout{}, width_mm, out);
  return pool_grid_fits(out);
}

nlohmann::json patterns_json(const ScanEvaluationOptions& options, const PatternsResults& results) {
  nlohmann::json patterns = nlohmann::json::array();
  for (const PatternMetrics& m : results.patterns) {
    patterns.push_back({{"pattern", m.pattern},
                        {"region_id", m.region_id},
                        {"final_state", m.final_state},
                        {"final_message", m.final_message},
                        {"local_time_s", m.local_time_s},
                        {"revisit_time_s", m.revisit_time_s},
                        {"path_length_mm", m.path_length_mm},
                        {"contact_samples", m.contact_samples},
                        {"coverage_percent", 100.0 * m.coverage.covered_fraction},
                        {"gap_count", m.coverage.gap_count},
                        {"largest_gap_um", m.coverage.largest_gap_um},
                        {"reversals", m.reversals},
                        {"backlash", {{"near_reversal_um_mean", m.reversal_dev_um_mean},
                                      {"near_reversal_um_max", m.reversal_dev_um_max},
                                      {"near_reversal_samples", m.reversal_samples},
                                      {"elsewhere_um_mean", m.other_dev_um_mean},
                                      {"elsewhere_um_max", m.other_dev_um_max},
                                      {"elsewhere_samples", m.other_samples}}}});
  }
  return {{"scenario", options.scenario_file},
          {"target_px", options.target_px},
          {"width_mm", options.width_mm},
          {"patterns", patterns}};
}

nlohmann::json mosaic_accuracy_json(const ScanEvaluationOptions& options, const MosaicAccuracyResults& results) {
  nlohmann::json scans = nlohmann::json::array();
  for (const MosaicScan& s : results.scans) {
    nlohmann::json scan = {{"region_id", s.region_id},
                           {"final_state", s.final_state},
                           {"um_per_px", s.um_per_px},
                           {"frames_used", s.frames_used},
                           {"frames_seen", s.frames_seen},
                           {"imaged_mm", {s.imaged_mm.x(), s.imaged_mm.y()}},
                           {"centre_offset_um", {s.centre_offset_um.x(), s.centre_offset_um.y()}}};
    if (s.tracked) scan["track"] = track_json(s.track);
    if (s.fitted) {
      scan["grid"] = fit_json(s.fit);
    } else {
      scan["grid_error"] = s.fit_message;
    }
    scans.push_back(scan);
  }
  return {{"scenario", options.scenario_file},
          {"target_px", options.target_px},
          {"width_mm", options.width_mm},
          {"scans", scans},
          {"grid",
           {{"fit", "rigid: rotation + translation, the scale fixed at the mosaic's um_per_pixel"},
            {"rms_um", results.grid_rms_um},
            {"max_um", results.grid_max_um},
            {"paper_um", 60.0},
            {"target_um", 30.0}}},
          {"repeatability",
           {{"scans", results.repeat_scans},
            {"deviation_um_mean", results.repeat_dev_um_mean},
            {"deviation_um_max", results.repeat_dev_um_max},
            {"spread_um", results.repeat_spread_um},
            {"paper_um", {50.0, 150.0}}}}};
}

}  // namespace endoscan::cli
