#include "endoscan/marker/pattern_identifier.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

namespace endoscan::marker {
namespace {

constexpr double kMinSeedSine = 0.2;  // seed triangles flatter than ~12 degrees are unstable
constexpr double kAffineSlack = 0.6;  // perspective over the plate vs the affine model
constexpr int kMaxRefineRounds = 10;
constexpr int kMinPoseDots = 4;       // a planar pose needs 4 points
constexpr int kAttemptsPerCandidate = 4;

double cross(const cv::Point2d& a, const cv::Point2d& b) { return a.x * b.y - a.y * b.x; }

/// Sine of the angle between the triangle's two edges from its first corner.
double seed_sine(const cv::Point2d& o, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d u = a - o;
  const cv::Point2d v = b - o;
  return std::abs(cross(u, v)) / std::max(std::hypot(u.x, u.y) * std::hypot(v.x, v.y), 1e-30);
}

std::vector<int> nearest(const std::vector<cv::Point2d>& points, int from, int count) {
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  auto dist = [&](int i) { return cv::norm(points[i] - points[from]); };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return dist(a) < dist(b); });
  order.erase(order.begin());  // itself
  if (static_cast<int>(order.size()) > count) order.resize(count);
  return order;
}

int matched(const PatternIdentifier::Assignment& a) {
  return static_cast<int>(std::count_if(a.begin(), a.end(), [](int i) { return i >= 0; }));
}

/// Two assignments conflict if they pair a dot or a blob with different partners.
bool conflict(const PatternIdentifier::Assignment& a, const PatternIdentifier::Assignment& b) {
  for (std::size_t j = 0; j < a.size(); ++j) {
    if (a[j] < 0) continue;
    if (b[j] >= 0 && b[j] != a[j]) return true;  // the same dot on another blob
    for (std::size_t k = 0; k < b.size(); ++k) {
      if (k != j && b[k] == a[j]) return true;  // the same blob as another dot
    }
  }
  return false;
}

/// (largest, smallest) singular value of a 2x2 matrix.
std::pair<double, double> singular_values(const cv::Matx22d& L) {
  const double det = cv::determinant(L);
  const double frob2 = L.dot(L);
  const double root = std::sqrt(std::max(0.0, frob2 * frob2 - 4.0 * det * det));
  return {std::sqrt(0.5 * (frob2 + root)), std::sqrt(std::max(0.0, 0.5 * (frob2 - root)))};
}

double median(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

void add_unique(const PatternIdentifier::Candidate& c,
                std::vector<PatternIdentifier::Candidate>* candidates) {
  for (const PatternIdentifier::Candidate& other : *candidates) {
    if (other.assignment == c.assignment) return;
  }
  candidates->push_back(c);
}

}  // namespace

PatternIdentifier::PatternIdentifier(const Marker& marker, const cv::Matx33d& K,
                                     const PatternIdentifierOptions& options)
    : options_(options),
      K_(K),
      half_width_m_(0.5 * marker.plate_width_m()),
      half_height_m_(0.5 * marker.plate_height_m()) {
  for (const MarkerDot& dot : marker.dots()) {
    model_.emplace_back(dot.x_m, dot.y_m);
    model_area_m2_.push_back(0.25 * CV_PI * dot.diameter_m * dot.diameter_m);
  }
  const double focal = std::sqrt(K_(0, 0) * K_(1, 1));
  max_scale_px_per_m_ = focal / options_.min_distance_m / kAffineSlack;
  min_scale_px_per_m_ = focal / options_.max_distance_m * kAffineSlack;
  min_cos_tilt_ = std::cos(options_.max_tilt_deg * CV_PI / 180.0);
  min_anisotropy_ = min_cos_tilt_ * kAffineSlack;
  build_model_triples();
}

void PatternIdentifier::build_model_triples() {
  min_spacing_m_ = std::numeric_limits<double>::infinity();
  for (int m = 0; m < static_cast<int>(model_.size()); ++m) {
    const std::vector<int> near = nearest(model_, m, options_.model_neighbours);
    min_spacing_m_ = std::min(min_spacing_m_, cv::norm(model_[near.front()] - model_[m]));
    for (std::size_t a = 0; a < near.size(); ++a) {
      for (std::size_t b = a + 1; b < near.size(); ++b) {
        if (seed_sine(model_[m], model_[near[a]], model_[near[b]]) < kMinSeedSine) continue;
        // Seen face-on through a camera (image y down) the plate appears mirrored: order each
        // dot triple clockwise in the plate so it pairs with counter-clockwise blob triples.
        const bool clockwise = cross(model_[near[a]] - model_[m], model_[near[b]] - model_[m]) < 0;
        model_triples_.push_back({m, clockwise ? near[a] : near[b], clockwise ? near[b] : near[a]});
      }
    }
  }
}

Identification PatternIdentifier::identify(const std::vector<cv::Point2d>& points_px,
                                           const std::vector<double>& ink_area_px) const {
  const int n = static_cast<int>(points_px.size());
  if (n < options_.min_dots || ink_area_px.size() != points_px.size()) {
    Identification none;
    none.outcome = n == 0 ? IdentifyOutcome::kNoPattern : IdentifyOutcome::kTooFew;
    none.message = std::to_string(n) + " blob(s) found, need " +
                   std::to_string(options_.min_dots) + " marker dots";
    return none;
  }
  std::vector<Candidate> coarse;
  collect_hypotheses(points_px, ink_area_px, &coarse);
  // Most seeds on the marker give the same assignment: keep one of each, most dots first.
  std::sort(coarse.begin(), coarse.end(), [](const Candidate& a, const Candidate& b) {
    return a.dots != b.dots ? a.dots > b.dots : a.assignment < b.assignment;
  });
  coarse.erase(std::unique(coarse.begin(), coarse.end(),
                           [](const Candidate& a, const Candidate& b) {
                             return a.assignment == b.assignment;
                           }),
               coarse.end());
  return decide(refine_distinct(points_px, ink_area_px, &coarse));
}

std::vector<PatternIdentifier::Candidate> PatternIdentifier::refine_distinct(
    const std::vector<cv::Point2d>& points, const std::vector<double>& ink,
    std::vector<Candidate>* coarse) const {
  // A hypothesis consistent with one already refined would converge onto it: refine only
  // those that conflict with every refined one (the alternatives an ambiguity test needs).
  std::vector<Candidate> refined;
  int attempts = 0;
  for (Candidate& c : *coarse) {
    if (static_cast<int>(refined.size()) >= options_.max_candidates ||
        attempts >= kAttemptsPerCandidate * options_.max_candidates) {
      break;
    }
    const bool known = std::any_of(refined.begin(), refined.end(), [&](const Candidate& r) {
      return !conflict(c.assignment, r.assignment);
    });
    if (known) continue;
    ++attempts;
    if (refine(points, ink, &c)) add_unique(c, &refined);
  }
  return refined;
}

void PatternIdentifier::collect_hypotheses(const std::vector<cv::Point2d>& points,
                                           const std::vector<double>& ink,
                                           std::vector<Candidate>* candidates) const {
  const int n = static_cast<int>(points.size());
  for (int i = 0; i < n; ++i) {
    const std::vector<int> near = nearest(points, i, options_.image_neighbours);
    for (std::size_t a = 0; a < near.size(); ++a) {
      for (std::size_t b = a + 1; b < near.size(); ++b) {
        if (seed_sine(points[i], points[near[a]], points[near[b]]) < kMinSeedSine) continue;
        const bool ccw = cross(points[near[a]] - points[i], points[near[b]] - points[i]) > 0;
        const std::array<int, 3> seed{i, ccw ? near[a] : near[b], ccw ? near[b] : near[a]};
        for (const std::array<int, 3>& triple : model_triples_) {
          try_seed(points, ink, seed, triple, candidates);
        }
      }
    }
  }
}

bool PatternIdentifier::plausible_affine(const cv::Matx22d& L) const {
  if (cv::determinant(L) >= 0.0) return false;  // mirrored: the plate's back
  const auto [s_max, s_min] = singular_values(L);
  return s_max < max_scale_px_per_m_ && s_max > min_scale_px_per_m_ &&
         s_min > s_max * min_anisotropy_;
}

void PatternIdentifier::try_seed(const std::vector<cv::Point2d>& points,
                                 const std::vector<double>& ink, const std::array<int, 3>& p,
                                 const std::array<int, 3>& m,
                                 std::vector<Candidate>* candidates) const {
  const cv::Point2d b1 = points[p[1]] - points[p[0]], b2 = points[p[2]] - points[p[0]];
  const cv::Point2d m1 = model_[m[1]] - model_[m[0]], m2 = model_[m[2]] - model_[m[0]];
  const cv::Matx22d B(b1.x, b2.x, b1.y, b2.y);
  const cv::Matx22d M(m1.x, m2.x, m1.y, m2.y);
  const cv::Matx22d L = B * M.inv();
  const double det = std::abs(cv::determinant(L));
  std::array<double, 3> r{};
  for (int k = 0; k < 3; ++k) r[k] = ink[p[k]] / (model_area_m2_[m[k]] * det);
  const auto [lo, hi] = std::minmax_element(r.begin(), r.end());
  if (*hi > options_.max_size_ratio * *lo || !plausible_affine(L)) return;
  const cv::Vec2d t = cv::Vec2d(points[p[0]].x, points[p[0]].y) -
                      L * cv::Vec2d(model_[m[0]].x, model_[m[0]].y);
  Candidate c = coarse_match(points, ink, {L, t}, std::cbrt(r[0] * r[1] * r[2]));
  if (c.dots >= std::max(kMinPoseDots, options_.min_dots - 1)) candidates->push_back(std::move(c));
}

PatternIdentifier::Candidate PatternIdentifier::coarse_match(const std::vector<cv::Point2d>& points,
                                                             const std::vector<double>& ink,
                                                             const Affine& affine,
                                                             double size_reference) const {
  const double det = std::abs(cv::determinant(affine.L));
  const double tolerance_px =
      options_.coarse_tolerance * min_spacing_m_ * singular_values(affine.L).second;
  const double tolerance2 = tolerance_px * tolerance_px;
  Candidate c;
  c.assignment.assign(model_.size(), -1);
  std::vector<bool> used(points.size(), false);
  for (std::size_t j = 0; j < model_.size(); ++j) {
    const cv::Vec2d q = affine.L * cv::Vec2d(model_[j].x, model_[j].y) + affine.t;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double dx = points[i].x - q[0], dy = points[i].y - q[1];
      if (used[i] || dx * dx + dy * dy > tolerance2) continue;
      const double r = ink[i] / (model_area_m2_[j] * det) / size_reference;
      if (r > options_.max_size_ratio || r * options_.max_size_ratio < 1.0) continue;
      c.assignment[j] = static_cast<int>(i);
      used[i] = true;
      ++c.dots;
      break;
    }
  }
  return c;
}

bool PatternIdentifier::refine(const std::vector<cv::Point2d>& points,
                               const std::vector<double>& ink, Candidate* candidate) const {
  // Alternate: fit a pose to the matches; while the fit is poor drop its worst match (a
  // coarse match can be a spurious blob that bends the fit), else re-match every dot to the
  // fitted pose, until the matches settle.
  for (int round = 0; round < kMaxRefineRounds; ++round) {
    cv::Vec3d rvec, tvec;
    if (!fit_pose(points, candidate->assignment, &rvec, &tvec) || !in_range(tvec)) return false;
    const std::vector<double> residual_px = residuals(points, candidate->assignment, rvec, tvec);
    if (residual_sigma(candidate->assignment, residual_px) > options_.max_sigma_px) {
      if (!drop_worst(residual_px, &candidate->assignment)) return false;
      continue;
    }
    Assignment next = match_to_pose(points, ink, rvec, tvec);
    if (next == candidate->assignment) break;
    candidate->assignment = std::move(next);
  }
  cv::Vec3d rvec, tvec;
  if (!fit_pose(points, candidate->assignment, &rvec, &tvec) || !in_range(tvec)) return false;
  candidate->facing = facing(rvec, tvec);
  candidate->dots = matched(candidate->assignment);
  candidate->unexplained = unexplained(points, candidate->assignment, rvec, tvec);
  candidate->sigma_px = residual_sigma(candidate->assignment,
                                       residuals(points, candidate->assignment, rvec, tvec));
  return candidate->dots >= kMinPoseDots && candidate->sigma_px <= options_.max_sigma_px;
}

bool PatternIdentifier::drop_worst(const std::vector<double>& residual_px,
                                   Assignment* assignment) {
  if (matched(*assignment) <= kMinPoseDots) return false;
  std::size_t worst = 0;
  for (std::size_t j = 0; j < assignment->size(); ++j) {
    if ((*assignment)[j] >= 0 && residual_px[j] > residual_px[worst]) worst = j;
  }
  (*assignment)[worst] = -1;
  return true;
}

/// sqrt(sum of squared residuals / (2N - 6)): the pixel noise a planar pose fit implies.
double PatternIdentifier::residual_sigma(const Assignment& assignment,
                                         const std::vector<double>& residual_px) {
  double sum2 = 0.0;
  int n = 0;
  for (std::size_t j = 0; j < assignment.size(); ++j) {
    if (assignment[j] < 0) continue;
    sum2 += residual_px[j] * residual_px[j];
    ++n;
  }
  return n > 3 ? std::sqrt(sum2 / (2.0 * n - 6.0)) : 0.0;
}

std::vector<double> PatternIdentifier::residuals(const std::vector<cv::Point2d>& points,
                                                 const Assignment& assignment,
                                                 const cv::Vec3d& rvec,
                                                 const cv::Vec3d& tvec) const {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  std::vector<double> residual_px(assignment.size(), 0.0);
  for (std::size_t j = 0; j < assignment.size(); ++j) {
    if (assignment[j] < 0) continue;
    const cv::Vec3d a = K_ * (R * cv::Vec3d(model_[j].x, model_[j].y, 0.0) + tvec);
    residual_px[j] = cv::norm(points[assignment[j]] - cv::Point2d(a[0] / a[2], a[1] / a[2]));
  }
  return residual_px;
}

bool PatternIdentifier::fit_pose(const std::vector<cv::Point2d>& points,
                                 const Assignment& assignment, cv::Vec3d* rvec,
                                 cv::Vec3d* tvec) const {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t j = 0; j < assignment.size(); ++j) {
    if (assignment[j] < 0) continue;
    object.emplace_back(model_[j].x, model_[j].y, 0.0);
    image.push_back(points[assignment[j]]);
  }
  if (static_cast<int>(object.size()) < kMinPoseDots) return false;
  return cv::solvePnP(object, image, K_, cv::noArray(), *rvec, *tvec, false, cv::SOLVEPNP_IPPE);
}

/// Blobs the assignment leaves unmatched although they lie on the plate it implies: a white
/// plate shows only its own dots, so each is evidence against the assignment.
int PatternIdentifier::unexplained(const std::vector<cv::Point2d>& points,
                                   const Assignment& assignment, const cv::Vec3d& rvec,
                                   const cv::Vec3d& tvec) const {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  const cv::Matx33d plane_to_image =
      K_ * cv::Matx33d(R(0, 0), R(0, 1), tvec[0], R(1, 0), R(1, 1), tvec[1], R(2, 0), R(2, 1), tvec[2]);
  const cv::Matx33d image_to_plane = plane_to_image.inv();
  std::vector<bool> used(points.size(), false);
  for (int i : assignment) {
    if (i >= 0) used[i] = true;
  }
  int count = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const cv::Vec3d q = image_to_plane * cv::Vec3d(points[i].x, points[i].y, 1.0);
    const bool on_plate = std::abs(q[0] / q[2]) < half_width_m_ && std::abs(q[1] / q[2]) < half_height_m_;
    count += (!used[i] && on_plate) ? 1 : 0;
  }
  return count;
}

bool PatternIdentifier::in_range(const cv::Vec3d& tvec) const {
  const double distance = cv::norm(tvec);
  return distance >= options_.min_distance_m && distance <= options_.max_distance_m;
}

/// Whether the plate's face is turned within max_tilt_deg of the line of sight.
bool PatternIdentifier::facing(const cv::Vec3d& rvec, const cv::Vec3d& tvec) const {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  const cv::Vec3d normal(R(0, 2), R(1, 2), R(2, 2));
  return -normal.dot(tvec) / cv::norm(tvec) >= min_cos_tilt_;
}

PatternIdentifier::Assignment PatternIdentifier::match_to_pose(
    const std::vector<cv::Point2d>& points, const std::vector<double>& ink,
    const cv::Vec3d& rvec, const cv::Vec3d& tvec) const {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  const cv::Vec3d kx = K_ * cv::Vec3d(R(0, 0), R(1, 0), R(2, 0));
  const cv::Vec3d ky = K_ * cv::Vec3d(R(0, 1), R(1, 1), R(2, 1));
  Assignment assignment(model_.size(), -1);
  std::vector<double> size_ratio(model_.size(), 0.0);
  for (std::size_t j = 0; j < model_.size(); ++j) {
    const cv::Vec3d a = K_ * (R * cv::Vec3d(model_[j].x, model_[j].y, 0.0) + tvec);
    if (a[2] <= 0.0) continue;
    const cv::Point2d q(a[0] / a[2], a[1] / a[2]);
    // Local area scale of the plate -> image map at this dot (d(u,v)/d(x,y) determinant).
    const double dudx = (kx[0] - q.x * kx[2]) / a[2], dudy = (ky[0] - q.x * ky[2]) / a[2];
    const double dvdx = (kx[1] - q.y * kx[2]) / a[2], dvdy = (ky[1] - q.y * ky[2]) / a[2];
    const double area_scale = std::abs(dudx * dvdy - dudy * dvdx);
    double best = options_.inlier_tolerance_px;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double d = cv::norm(points[i] - q);
      if (d > best) continue;
      best = d;
      assignment[j] = static_cast<int>(i);
      size_ratio[j] = ink[i] / (model_area_m2_[j] * area_scale);
    }
  }
  drop_size_outliers(size_ratio, &assignment);
  return assignment;
}

/// Unmatches dots whose blob's ink area is off the pattern's median (a small dot on a big
/// dot's place) and blobs claimed by two dots.
void PatternIdentifier::drop_size_outliers(const std::vector<double>& size_ratio,
                                           Assignment* assignment) const {
  std::vector<double> ratios;
  for (std::size_t j = 0; j < assignment->size(); ++j) {
    if ((*assignment)[j] >= 0) ratios.push_back(size_ratio[j]);
  }
  if (ratios.empty()) return;
  const double reference = median(ratios);
  const Assignment before = *assignment;
  for (std::size_t j = 0; j < before.size(); ++j) {
    if (before[j] < 0) continue;
    const double r = size_ratio[j] / reference;
    const bool duplicate = std::count(before.begin(), before.end(), before[j]) > 1;
    if (duplicate || r > options_.max_size_ratio || r * options_.max_size_ratio < 1.0) {
      (*assignment)[j] = -1;
    }
  }
}

Identification PatternIdentifier::decide(std::vector<Candidate> refined) const {
  Identification result;
  std::stable_sort(refined.begin(), refined.end(), [](const Candidate& a, const Candidate& b) {
    if (a.facing != b.facing) return a.facing;
    return a.support() != b.support() ? a.support() > b.support() : a.sigma_px < b.sigma_px;
  });
  if (refined.empty() || !refined.front().facing) {
    const bool oblique = !refined.empty() && refined.front().support() >= options_.min_dots;
    result.outcome = oblique ? IdentifyOutcome::kAmbiguous : IdentifyOutcome::kNoPattern;
    result.message = oblique ? "the dots fit the pattern only seen more than " +
                                   std::to_string(static_cast<int>(options_.max_tilt_deg)) +
                                   " deg from face-on: refusing"
                             : "no arrangement of the blobs matches the marker's dot pattern";
    return result;
  }
  const Candidate& best = refined.front();
  // An oblique (implausible) fit still counts against the best: it explains the blobs too.
  for (std::size_t k = 1; k < refined.size(); ++k) {
    if (conflict(best.assignment, refined[k].assignment)) {
      result.runner_up_dots = std::max(result.runner_up_dots, refined[k].support());
    }
  }
  for (std::size_t j = 0; j < best.assignment.size(); ++j) {
    if (best.assignment[j] < 0) continue;
    result.model_index.push_back(static_cast<int>(j));
    result.point_index.push_back(best.assignment[j]);
  }
  result.sigma_px = best.sigma_px;
  result.score = best.support() - result.runner_up_dots;
  classify(best.dots, best.unexplained, &result);
  return result;
}

void PatternIdentifier::classify(int dots, int unexplained, Identification* result) const {
  std::string counts =
      std::to_string(dots) + " of " + std::to_string(model_.size()) + " dots matched";
  if (unexplained > 0) counts += " with " + std::to_string(unexplained) + " stray blob(s) on the plate";
  if (dots - unexplained < options_.min_dots) {
    result->outcome = IdentifyOutcome::kTooFew;
    result->message = counts + ", need " + std::to_string(options_.min_dots) +
                      ": marker partly hidden or out of view";
  } else if (result->score < options_.ambiguity_margin) {
    result->outcome = IdentifyOutcome::kAmbiguous;
    result->message = counts + " but another assignment matches " +
                      std::to_string(result->runner_up_dots) + ": refusing to guess";
  } else {
    result->outcome = IdentifyOutcome::kIdentified;
    result->message = counts;
  }
}

}  // namespace endoscan::marker
