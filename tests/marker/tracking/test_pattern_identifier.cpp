// PatternIdentifier on synthetic projections of the KeyDot pattern: random poses, dots
// removed, spurious blobs added. It may refuse; it must never assign a blob to the wrong dot.
#include "endoscan/marker/pattern_identifier.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

namespace endoscan::marker {
namespace {

const char* const kMarkerPath = ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml";
constexpr double kDeg = M_PI / 180.0;

const Marker& marker() {
  static const Marker instance = Marker::load(kMarkerPath);
  return instance;
}

/// The simulated laparoscope's left K.
cv::Matx33d camera_matrix() { return {835.2, 0.0, 364.8, 0.0, 838.6, 285.3, 0.0, 0.0, 1.0}; }

/// A marker pose facing the camera: `distance_m` ahead (off-axis by up to 15 mm), rolled by
/// `roll_rad` about its normal, its face tilted by `tilt_rad` about a random axis in its plane.
struct SyntheticView {
  cv::Vec3d rvec, tvec;
};

SyntheticView random_view(std::mt19937& random, double max_tilt_rad) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double roll = 2.0 * M_PI * unit(random);
  const double tilt = max_tilt_rad * unit(random);
  const double axis = 2.0 * M_PI * unit(random);
  // Face-on: x_M right, y_M up in the image, z_M toward the camera.
  const cv::Matx33d face_on(1, 0, 0, 0, -1, 0, 0, 0, -1);
  cv::Matx33d roll_m, tilt_m;
  cv::Rodrigues(cv::Vec3d(0, 0, roll), roll_m);
  cv::Rodrigues(cv::Vec3d(std::cos(axis), std::sin(axis), 0.0) * tilt, tilt_m);
  SyntheticView view;
  cv::Rodrigues(tilt_m * face_on * roll_m, view.rvec);
  view.tvec = cv::Vec3d(0.03 * (unit(random) - 0.5), 0.03 * (unit(random) - 0.5),
                        0.055 + 0.035 * unit(random));
  return view;
}

/// Projected dot centres (ideal pixels, 0.1 px noise) and ink areas (10% noise).
struct SyntheticBlobs {
  std::vector<cv::Point2d> points;
  std::vector<double> ink;
  std::vector<int> truth;  ///< model dot of each point, -1 for a spurious one
};

SyntheticBlobs project(const SyntheticView& view, std::mt19937& random) {
  std::normal_distribution<double> pixel_noise(0.0, 0.1), size_noise(1.0, 0.1);
  std::vector<cv::Point3d> object;
  for (const MarkerDot& dot : marker().dots()) object.emplace_back(dot.x_m, dot.y_m, 0.0);
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, view.rvec, view.tvec, camera_matrix(), cv::noArray(), image);
  SyntheticBlobs blobs;
  const double scale = 835.0 / view.tvec[2];
  for (std::size_t j = 0; j < image.size(); ++j) {
    const double d = marker().dots()[j].diameter_m * scale;
    cv::Matx33d R;
    cv::Rodrigues(view.rvec, R);
    blobs.points.emplace_back(image[j].x + pixel_noise(random), image[j].y + pixel_noise(random));
    blobs.ink.push_back(0.25 * M_PI * d * d * std::abs(R(2, 2)) * size_noise(random));
    blobs.truth.push_back(static_cast<int>(j));
  }
  return blobs;
}

void keep_random(SyntheticBlobs* blobs, int keep, std::mt19937& random) {
  std::vector<int> order(blobs->points.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), random);
  SyntheticBlobs kept;
  for (int k = 0; k < keep; ++k) {
    kept.points.push_back(blobs->points[order[k]]);
    kept.ink.push_back(blobs->ink[order[k]]);
    kept.truth.push_back(blobs->truth[order[k]]);
  }
  *blobs = kept;
}

/// Spurious blobs around the plate (tissue texture, the instrument: a clean white plate has
/// none), sized like either dot class: in the plate's plane, 0.5-8 mm beyond its edge.
void add_spurious(SyntheticBlobs* blobs, const SyntheticView& view, int count,
                  std::mt19937& random) {
  const double half_w = 0.5 * marker().plate_width_m() + 5e-4;
  const double half_h = 0.5 * marker().plate_height_m() + 5e-4;
  std::uniform_real_distribution<double> x(-half_w - 0.008, half_w + 0.008);
  std::uniform_real_distribution<double> y(-half_h - 0.008, half_h + 0.008);
  std::uniform_int_distribution<std::size_t> pick(0, blobs->ink.size() - 1);
  std::vector<cv::Point3d> object;
  while (static_cast<int>(object.size()) < count) {
    const cv::Point3d p(x(random), y(random), 0.0);
    if (std::abs(p.x) > half_w || std::abs(p.y) > half_h) object.push_back(p);
  }
  if (object.empty()) return;
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, view.rvec, view.tvec, camera_matrix(), cv::noArray(), image);
  for (const cv::Point2d& p : image) {
    blobs->points.push_back(p);
    blobs->ink.push_back(blobs->ink[pick(random)]);
    blobs->truth.push_back(-1);
  }
}

/// Spurious blobs on the plate itself (an adversarial case: a clean plate has none), at
/// least 6 px from where any dot projects.
void add_on_plate(SyntheticBlobs* blobs, const std::vector<cv::Point2d>& all_dots, int count,
                  std::mt19937& random) {
  cv::Point2d low(1e9, 1e9), high(-1e9, -1e9);
  for (const cv::Point2d& p : all_dots) {
    low = {std::min(low.x, p.x), std::min(low.y, p.y)};
    high = {std::max(high.x, p.x), std::max(high.y, p.y)};
  }
  std::uniform_real_distribution<double> u(low.x, high.x), v(low.y, high.y);
  std::uniform_int_distribution<std::size_t> pick(0, blobs->ink.size() - 1);
  for (int k = 0; k < count; ++k) {
    cv::Point2d p(u(random), v(random));
    const auto near_dot = [&](const cv::Point2d& q) {
      return std::any_of(all_dots.begin(), all_dots.end(),
                         [&](const cv::Point2d& d) { return cv::norm(d - q) < 6.0; });
    };
    while (near_dot(p)) p = cv::Point2d(u(random), v(random));
    blobs->points.push_back(p);
    blobs->ink.push_back(blobs->ink[pick(random)]);
    blobs->truth.push_back(-1);
  }
}

struct Tally {
  int correct = 0, refused = 0, wrong = 0;
  int trials() const { return correct + refused + wrong; }
};

/// Correct: every assignment right. Wrong: any blob given to the wrong dot.
void score(const SyntheticBlobs& blobs, const Identification& id, Tally* tally) {
  if (!id.identified()) {
    ++tally->refused;
    return;
  }
  for (std::size_t k = 0; k < id.model_index.size(); ++k) {
    if (blobs.truth[id.point_index[k]] != id.model_index[k]) {
      ++tally->wrong;
      return;
    }
  }
  ++tally->correct;
}

enum class Clutter { kAround, kOnPlate };

Tally run_trials(int keep, int spurious, Clutter clutter, int trials, std::uint32_t seed) {
  const PatternIdentifier identifier(marker(), camera_matrix());
  std::mt19937 random(seed);
  Tally tally;
  for (int trial = 0; trial < trials; ++trial) {
    const SyntheticView view = random_view(random, 50 * kDeg);
    SyntheticBlobs blobs = project(view, random);
    const std::vector<cv::Point2d> all_dots = blobs.points;
    keep_random(&blobs, keep, random);
    if (clutter == Clutter::kAround) {
      add_spurious(&blobs, view, spurious, random);
    } else {
      add_on_plate(&blobs, all_dots, spurious, random);
    }
    score(blobs, identifier.identify(blobs.points, blobs.ink), &tally);
  }
  return tally;
}

TEST(PatternIdentifier, DotsRemovedAndBlobsAddedNeverGiveAWrongAssignment) {
  for (int keep = 5; keep <= 11; ++keep) {
    for (int spurious : {0, 4}) {
      const Tally tally = run_trials(keep, spurious, Clutter::kAround, 60, 100 + keep);
      EXPECT_EQ(tally.wrong, 0) << keep << " dots, " << spurious << " spurious";
      // Measured: >= 97% identified with 6+ dots, ~93% with 5 (the rest refused).
      const double wanted = keep >= 6 ? 0.9 : 0.75;
      EXPECT_GE(tally.correct, wanted * tally.trials()) << keep << " dots, " << spurious
                                                        << " spurious";
    }
  }
}

TEST(PatternIdentifier, BlobsOnThePlateItselfAreRefusedOrExplainedNeverMisassigned) {
  for (int keep : {5, 7, 11}) {
    const Tally tally = run_trials(keep, 2, Clutter::kOnPlate, 80, 300 + keep);
    EXPECT_EQ(tally.wrong, 0) << keep << " dots";
    if (keep == 11) {
      EXPECT_GE(tally.correct, 0.9 * tally.trials());
    }
  }
}

TEST(PatternIdentifier, FaceOnPatternIsIdentifiedWithMargin) {
  std::mt19937 random(3);
  SyntheticView view{cv::Vec3d(M_PI, 0.0, 0.0), cv::Vec3d(0.0, 0.0, 0.06)};
  const SyntheticBlobs blobs = project(view, random);
  const Identification id = PatternIdentifier(marker(), camera_matrix()).identify(blobs.points, blobs.ink);
  ASSERT_TRUE(id.identified()) << id.message;
  EXPECT_EQ(id.model_index.size(), 11U);
  EXPECT_GE(id.score, 5);
  EXPECT_LT(id.sigma_px, 0.3);
  Tally tally;
  score(blobs, id, &tally);
  EXPECT_EQ(tally.correct, 1);
}

TEST(PatternIdentifier, MirroredOrRandomBlobsAreNotThePattern) {
  std::mt19937 random(4);
  const PatternIdentifier identifier(marker(), camera_matrix());
  SyntheticBlobs blobs = project({cv::Vec3d(M_PI, 0.0, 0.0), cv::Vec3d(0.0, 0.0, 0.06)}, random);
  for (cv::Point2d& p : blobs.points) p.x = 2.0 * 364.8 - p.x;  // the plate seen from behind
  EXPECT_FALSE(identifier.identify(blobs.points, blobs.ink).identified());
  std::uniform_real_distribution<double> u(250.0, 450.0), v(200.0, 360.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<cv::Point2d> points;
    points.reserve(14);
    for (int k = 0; k < 14; ++k) points.emplace_back(u(random), v(random));
    const std::vector<double> ink(points.size(), 180.0);
    EXPECT_FALSE(identifier.identify(points, ink).identified()) << "trial " << trial;
  }
  const Identification few = identifier.identify({{1, 2}, {3, 4}}, {100.0, 100.0});
  EXPECT_EQ(few.outcome, IdentifyOutcome::kTooFew);
  EXPECT_EQ(identifier.identify({}, {}).outcome, IdentifyOutcome::kNoPattern);
}

}  // namespace
}  // namespace endoscan::marker
