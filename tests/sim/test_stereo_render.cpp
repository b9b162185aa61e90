// The simulated stereo laparoscope: camera model, CameraInfo, marker file, instrument geometry
// and the renderer's geometry (depth, marker dots, occlusion, disparity).
#include "endoscan/sim/camera_model.hpp"
#include "endoscan/sim/instrument.hpp"
#include "endoscan/sim/macro_texture.hpp"
#include "endoscan/sim/marker.hpp"
#include "endoscan/sim/stereo_renderer.hpp"
#include "endoscan/sim/surface.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>
#include <string>

namespace endoscan::sim {
namespace {

const std::string kMarkerPath = ENDOSCAN_SOURCE_DIR "/config/marker/keydot.yaml";

// ---------------------------------------------------------------------------------------------
// Scene shared by the rendering tests: the default kidney-like surface 68 mm ahead, tilted by
// 26 degrees about x so that its normals vary in the view.
Pose tissue_pose() {
  Pose pose = Pose::Identity();
  pose.linear() = rotation_aiming_z(Vec3(0.0, std::sin(0.45), -std::cos(0.45)));
  pose.translation() = Vec3(0.0, 0.0, 0.068);
  return pose;
}

struct Scene {
  Surface surface{SurfaceConfig{}, tissue_pose()};
  MacroTexture texture{MacroTextureConfig{}};
  Marker marker = Marker::load(kMarkerPath);
  StereoCamera camera = make_stereo_camera();
};

const Scene& scene() {
  static const Scene instance;
  return instance;
}

InstrumentConfig pitched_instrument() {
  InstrumentConfig config;
  config.shaft_pitch_rad = 0.6;  // the shaft's far end swings in front of the marker face
  return config;
}

/// Specular off (highlights are view-dependent and would bias the disparity check), the
/// default coaxial instrument.
StereoRenderer& plain_renderer() {
  static StereoRenderer renderer = [] {
    StereoRendererConfig config;
    config.specular = false;
    return StereoRenderer(config, scene().camera, scene().surface, scene().texture,
                          Instrument(InstrumentConfig{}, scene().marker));
  }();
  return renderer;
}

/// All defaults, with the wrist pitched so the shaft can stand between camera and marker.
StereoRenderer& pitched_renderer() {
  static StereoRenderer renderer(StereoRendererConfig{}, scene().camera, scene().surface,
                                 scene().texture,
                                 Instrument(pitched_instrument(), scene().marker));
  return renderer;
}

/// The tip pose that puts the marker centre at `centre` (camera frame), upright (x_M right,
/// y_M up in the image), its face turned toward the camera, then turned about the camera's
/// y axis by `azimuth_rad` and its x axis by `elevation_rad` (the camera then sees the face
/// from above its normal, toward +y_M: along the shaft).
Pose tip_for_marker(const Instrument& instrument, const Vec3& centre, double elevation_rad,
                    double azimuth_rad = 0.0) {
  Eigen::Matrix3d upright;
  upright.col(0) = Vec3::UnitX();
  upright.col(1) = -Vec3::UnitY();
  upright.col(2) = -Vec3::UnitZ();
  Pose T_camera_marker = Pose::Identity();
  T_camera_marker.linear() = Eigen::AngleAxisd(elevation_rad, Vec3::UnitX()) *
                             Eigen::AngleAxisd(azimuth_rad, Vec3::UnitY()) * upright;
  T_camera_marker.translation() = centre;
  return T_camera_marker * instrument.T_M_D();
}

/// Dark filled ellipses: connected components of grey < 90 (ink renders at ~10-20, the white
/// plate at 180-255, so 90 sits mid-edge and the centroid is unbiased) whose area matches
/// the ellipse of their second moments (area = 4 pi sqrt(det covariance) for an ellipse).
std::vector<cv::Point2d> dark_blobs(const cv::Mat& bgr) {
  cv::Mat grey, labels, stats, centroids;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const int count = cv::connectedComponentsWithStats(grey < 90, labels, stats, centroids, 8);
  std::vector<cv::Point2d> blobs;
  for (int i = 1; i < count; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < 25 || area > 4000) continue;
    const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    const cv::Moments m = cv::moments(labels(box) == i, true);
    const double det = (m.mu20 * m.mu02 - m.mu11 * m.mu11) / (m.m00 * m.m00);  // of covariance
    const double ellipse_fit = m.m00 / (4.0 * CV_PI * std::sqrt(std::max(det, 1e-12)));
    if (ellipse_fit < 0.9 || ellipse_fit > 1.1) continue;
    blobs.emplace_back(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
  }
  return blobs;
}

double nearest_blob_px(const std::vector<cv::Point2d>& blobs, const Eigen::Vector2d& pixel) {
  double best = 1e9;
  for (const cv::Point2d& b : blobs) {
    best = std::min(best, std::hypot(b.x - pixel.x(), b.y - pixel.y()));
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// Camera model

TEST(CameraModel, ProjectionMatchesOpenCvProjectPoints) {
  for (const CameraModel& camera : {scene().camera.left, scene().camera.right}) {
    std::mt19937 random(42);
    std::uniform_real_distribution<double> lateral(-0.03, 0.03);
    std::uniform_real_distribution<double> depth(0.03, 0.12);
    std::vector<cv::Point3d> points;
    points.reserve(500);
    for (int i = 0; i < 500; ++i) {
      points.emplace_back(lateral(random), lateral(random), depth(random));
    }
    cv::Mat k(3, 3, CV_64F), d(1, 5, CV_64F);
    cv::eigen2cv(camera.K(), k);
    const auto dist = camera.distortion();
    for (int i = 0; i < 5; ++i) d.at<double>(i) = dist[i];
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, expected);
    double worst = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto pixel = camera.project({points[i].x, points[i].y, points[i].z});
      ASSERT_TRUE(pixel.has_value());
      worst = std::max(worst, std::hypot(pixel->x() - expected[i].x, pixel->y() - expected[i].y));
    }
    // Same formula in double precision: only rounding separates the two.
    EXPECT_LT(worst, 1e-6) << "max |ours - cv::projectPoints| in px";
  }
}

TEST(CameraModel, BackProjectionRoundTrip) {
  const CameraModel& camera = scene().camera.left;
  double worst = 0.0;
  for (int v = 0; v <= 575; v += 23) {
    for (int u = 0; u <= 719; u += 29) {
      const Vec3 ray = camera.back_project(Eigen::Vector2d(u, v));
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      const auto pixel = camera.project(0.07 * ray);
      ASSERT_TRUE(pixel.has_value());
      worst = std::max(worst, (*pixel - Eigen::Vector2d(u, v)).norm());
    }
  }
  // Newton's method converges quadratically; 1e-6 px leaves rounding room only.
  EXPECT_LT(worst, 1e-6);
  EXPECT_FALSE(camera.project(Vec3(0.0, 0.0, -0.05)).has_value());
}

TEST(CameraModel, RejectsBadIntrinsics) {
  auto message = [](CameraModelConfig config) {
    try {
      CameraModel camera(config);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CameraModelConfig zero_focal;
  zero_focal.fx_px = 0.0;
  EXPECT_NE(message(zero_focal).find("fx_px"), std::string::npos);
  CameraModelConfig nan_centre;
  nan_centre.cy_px = std::nan("");
  EXPECT_NE(message(nan_centre).find("cy_px"), std::string::npos);
  CameraModelConfig folding;
  folding.k1 = -1.5;  // barrel so strong the image folds over before its corners
  EXPECT_NE(message(folding).find("folds"), std::string::npos);
  StereoCameraConfig no_baseline;
  no_baseline.baseline_m = 0.0;
  EXPECT_THROW(make_stereo_camera(no_baseline), std::invalid_argument);
}

TEST(CameraModel, CameraInfoAsRosPublishesIt) {
  const StereoCamera& pair = scene().camera;
  const CameraInfo& left = pair.left_info;
  const CameraInfo& right = pair.right_info;
  for (const CameraInfo* info : {&left, &right}) {
    EXPECT_EQ(info->width, 720u);
    EXPECT_EQ(info->height, 576u);
    EXPECT_EQ(info->distortion_model, "plumb_bob");
    ASSERT_EQ(info->d.size(), 5u);
    for (int i = 0; i < 9; ++i) EXPECT_EQ(info->r[i], (i % 4 == 0) ? 1.0 : 0.0) << "R[" << i << "]";
    EXPECT_EQ(info->binning_x, 0u);
    EXPECT_FALSE(info->roi_do_rectify);
  }
  const auto& l = pair.left.config();
  const auto& r = pair.right.config();
  EXPECT_EQ(left.k, (std::array<double, 9>{l.fx_px, 0, l.cx_px, 0, l.fy_px, l.cy_px, 0, 0, 1}));
  EXPECT_EQ(right.k, (std::array<double, 9>{r.fx_px, 0, r.cx_px, 0, r.fy_px, r.cy_px, 0, 0, 1}));
  EXPECT_EQ(right.d, (std::vector<double>{r.k1, r.k2, r.p1, r.p2, r.k3}));
  // Both rectified cameras share the left K'; only the right P carries Tx = -fx' * B.
  const std::array<double, 12> p_left{l.fx_px, 0, l.cx_px, 0, 0, l.fy_px, l.cy_px, 0, 0, 0, 1, 0};
  EXPECT_EQ(left.p, p_left);
  std::array<double, 12> p_right = p_left;
  p_right[3] = -l.fx_px * 0.005;
  for (int i = 0; i < 12; ++i) EXPECT_DOUBLE_EQ(right.p[i], p_right[i]) << "P[" << i << "]";
  EXPECT_DOUBLE_EQ(pair.T_left_right.translation().x(), 0.005);

  const std::string yaml = camera_calibration_yaml(right, "stereo_right");
  for (const char* key : {"image_width: 720", "camera_name: stereo_right", "camera_matrix:",
                          "distortion_model: plumb_bob", "distortion_coefficients:",
                          "rectification_matrix:", "projection_matrix:", "cols: 4"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key;
  }
}

// ---------------------------------------------------------------------------------------------
// Marker file

/// Writes `text` to a temporary marker file and returns the loader's error message.
std::string load_error(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  try {
    Marker::load(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

std::string keydot_text() {
  std::ifstream file(kMarkerPath);
  return std::string(std::istreambuf_iterator<char>(file), {});
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(Marker, LoadsTheSharedKeydotFile) {
  const Marker& marker = scene().marker;
  EXPECT_EQ(marker.name(), "keydot_probe_adapter");
  EXPECT_EQ(marker.dots().size(), 11u);
  EXPECT_DOUBLE_EQ(marker.plate_width_m(), 0.010);
  EXPECT_DOUBLE_EQ(marker.plate_height_m(), 0.008);
  EXPECT_NEAR(marker.dots()[0].diameter_m, 0.0016, 1e-12);
  EXPECT_DOUBLE_EQ(marker.ink(marker.dots()[3].x_m, marker.dots()[3].y_m, 1e-4), 1.0);
  EXPECT_DOUBLE_EQ(marker.ink(0.0049, -0.0039, 1e-4), 0.0);  // a plate corner is white
}

/// Maps `subset` by every similarity (rotation, uniform scale 0.5-2, translation, optionally
/// a reflection) fixed by sending its first two dots onto an ordered pair of pattern dots;
/// counts the maps other than the identity that land every dot within `tolerance` of a dot.
int other_matches(const std::vector<std::complex<double>>& dots, const std::vector<int>& subset,
                  double tolerance) {
  int matches = 0;
  for (int c = 0; c < static_cast<int>(dots.size()); ++c) {
    for (int d = 0; d < static_cast<int>(dots.size()); ++d) {
      for (const bool mirror : {false, true}) {
        if (c == d) continue;
        auto at = [&](int i) { return mirror ? std::conj(dots[i]) : dots[i]; };
        const std::complex<double> scale = (dots[d] - dots[c]) / (at(subset[1]) - at(subset[0]));
        if (std::abs(scale) < 0.5 || std::abs(scale) > 2.0) continue;
        bool all = true, identity = !mirror && c == subset[0] && d == subset[1];
        for (int s : subset) {
          const std::complex<double> q = dots[c] + scale * (at(s) - at(subset[0]));
          const auto hit = std::min_element(dots.begin(), dots.end(), [&](auto a, auto b) {
            return std::abs(a - q) < std::abs(b - q);
          });
          all = all && std::abs(*hit - q) < tolerance;
        }
        matches += (all && !identity) ? 1 : 0;
      }
    }
  }
  return matches;
}

TEST(Marker, PatternHasNoSymmetryAndAnySixDotsIdentifyIt) {
  std::vector<std::complex<double>> dots;
  for (const MarkerDot& dot : scene().marker.dots()) dots.emplace_back(dot.x_m, dot.y_m);
  std::vector<int> all(dots.size());
  std::iota(all.begin(), all.end(), 0);
  // 0.3 mm: about 4 px at 60 mm, well above the tracker's centroid error.
  EXPECT_EQ(other_matches(dots, all, 3e-4), 0) << "the pattern maps onto itself";
  const int n = static_cast<int>(dots.size());
  int ambiguous = 0;
  for (int mask = 0; mask < (1 << n); ++mask) {
    if (__builtin_popcount(mask) != 6) continue;
    std::vector<int> subset;
    for (int i = 0; i < n; ++i) if (mask & (1 << i)) subset.push_back(i);
    ambiguous += other_matches(dots, subset, 3e-4) > 0 ? 1 : 0;
  }
  EXPECT_EQ(ambiguous, 0) << "6-dot subsets that match the pattern elsewhere";
}

TEST(Marker, ErrorsNameTheFileAndTheKey) {
  const std::string text = keydot_text();
  const std::string missing = load_error(
      "missing.yaml", replace_once(text, "{x_mm: 1.5, y_mm: 2.5, diameter_mm: 1.0}",
                                   "{x_mm: 1.5, y_mm: 2.5}"));
  EXPECT_NE(missing.find("missing.yaml"), std::string::npos) << missing;
  EXPECT_NE(missing.find("dots[2].diameter_mm: missing"), std::string::npos) << missing;

  const std::string negative = load_error(
      "negative.yaml", replace_once(text, "{x_mm: 1.5, y_mm: 2.5, diameter_mm: 1.0}",
                                    "{x_mm: 1.5, y_mm: 2.5, diameter_mm: -1.0}"));
  EXPECT_NE(negative.find("negative.yaml: dots[2].diameter_mm: must be in"), std::string::npos)
      << negative;
  const std::string word = load_error(
      "word.yaml", replace_once(text, "diameter_mm: 1.6}", "diameter_mm: large}"));
  EXPECT_NE(word.find("word.yaml: dots[0].diameter_mm: expected a number"), std::string::npos)
      << word;
  const std::string unknown =
      load_error("unknown.yaml",
                 replace_once(text, "plate_width_mm:", "colour: black\nplate_width_mm:"));
  EXPECT_NE(unknown.find("unknown.yaml: colour: unknown key"), std::string::npos) << unknown;
  const std::string off_plate = load_error(
      "off.yaml", replace_once(text, "{x_mm: 3.9, y_mm: -2.2,", "{x_mm: 4.8, y_mm: -2.2,"));
  EXPECT_NE(off_plate.find("off.yaml: dots[10].x_mm: dot runs off the plate"), std::string::npos)
      << off_plate;
  const std::string overlap = load_error(
      "overlap.yaml", replace_once(text, "{x_mm: -1.2, y_mm: 2.9,", "{x_mm: -2.6, y_mm: 2.6,"));
  EXPECT_NE(overlap.find("overlap.yaml: dots[1]: closer than"), std::string::npos) << overlap;
  const std::string syntax = load_error("syntax.yaml", replace_once(text, "dots:\n", "dots: [\n"));
  EXPECT_NE(syntax.find("syntax.yaml: line "), std::string::npos) << syntax;
  EXPECT_NE(load_error("absent/none.yaml", "").find("cannot open"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Instrument

TEST(Instrument, MarkerToTipTransformAndMesh) {
  const Instrument instrument(InstrumentConfig{}, scene().marker);
  // The tip sits 20 mm "below" the marker centre and 3.5 mm behind its face.
  const Vec3 tip_in_marker = instrument.T_M_D() * Vec3::Zero();
  EXPECT_TRUE(tip_in_marker.isApprox(Vec3(0.0, -0.020, -0.0035), 1e-12))
      << tip_in_marker.transpose();
  // The face looks along -y_D; y_M runs up the probe (-z_D).
  EXPECT_TRUE(instrument.T_D_M().linear().col(2).isApprox(-Vec3::UnitY(), 1e-12));
  EXPECT_TRUE(instrument.T_D_M().linear().col(1).isApprox(-Vec3::UnitZ(), 1e-12));
  EXPECT_TRUE(instrument.T_D_W().translation().isApprox(Vec3(0, 0, -0.026), 1e-12));
  // Counter-clockwise winding agrees with the stored (outward) normals on every triangle.
  const InstrumentMesh& mesh = instrument.mesh();
  int faces = 0;
  for (const InstrumentMesh::Triangle& t : mesh.triangles) {
    const Vec3 n = (mesh.vertices[t.v[1]] - mesh.vertices[t.v[0]])
                       .cross(mesh.vertices[t.v[2]] - mesh.vertices[t.v[0]]);
    const Vec3 stored = mesh.normals[t.v[0]] + mesh.normals[t.v[1]] + mesh.normals[t.v[2]];
    EXPECT_GT(n.dot(stored), 0.0);
    faces += t.material == InstrumentMaterial::kMarkerFace ? 1 : 0;
  }
  EXPECT_EQ(faces, 2);
  InstrumentConfig bad;
  bad.probe_diameter_m = -1.0;
  try {
    Instrument broken(bad, scene().marker);
    ADD_FAILURE() << "accepted a negative diameter";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("probe_diameter_m"), std::string::npos);
  }
}

// ---------------------------------------------------------------------------------------------
// Rendering

TEST(StereoRenderer, ImagesAndDepthHaveRosLayouts) {
  const StereoFrame frame = plain_renderer().render_tissue_only();
  for (const cv::Mat* image : {&frame.left_bgr, &frame.right_bgr}) {
    EXPECT_EQ(image->type(), CV_8UC3);
    EXPECT_EQ(image->cols, 720);
    EXPECT_EQ(image->rows, 576);
  }
  EXPECT_EQ(frame.left_depth_m.type(), CV_32F);
  EXPECT_EQ(frame.left_depth_m.size(), cv::Size(720, 576));
  EXPECT_TRUE(frame.left_dots.empty());
  EXPECT_EQ(frame.left_depth_m.at<float>(5, 5), 0.0f);  // the corner misses the tissue patch
}

TEST(StereoRenderer, DepthEqualsTheSurfaceIntersection) {
  const StereoFrame frame = plain_renderer().render_tissue_only();
  const CameraModel& camera = scene().camera.left;
  double worst = 0.0;
  int checked = 0;
  for (int v = 188; v <= 388; v += 25) {
    for (int u = 260; u <= 460; u += 25) {
      const auto hit = scene().surface.intersect_camera(Vec3::Zero(), camera.back_project({u, v}));
      ASSERT_TRUE(hit.has_value()) << u << "," << v;
      worst = std::max(worst, std::abs(frame.left_depth_m.at<float>(v, u) - hit->z()));
      ++checked;
    }
  }
  // The image centre itself, as the brief states it.
  const auto centre =
      scene().surface.intersect_camera(Vec3::Zero(), camera.back_project({360, 288}));
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(frame.left_depth_m.at<float>(288, 360), centre->z(), 5e-5);
  // Budget 0.05 mm: the 0.25 mm mesh's chord error is < 5 um here, the distortion remap's
  // 1/32 px map quantisation moves depth by < 2 um on this slope, float storage 4 nm.
  EXPECT_LT(worst, 5e-5) << "over " << checked << " pixels";
}

TEST(StereoRenderer, MarkerDotsAppearWhereProjected) {
  StereoRenderer& renderer = plain_renderer();
  const Pose tip = tip_for_marker(renderer.instrument(), Vec3(0.004, -0.006, 0.050), 0.3);
  const StereoFrame frame = renderer.render(tip);
  for (const auto* side : {&frame.left_dots, &frame.right_dots}) {
    const cv::Mat& image = side == &frame.left_dots ? frame.left_bgr : frame.right_bgr;
    const std::vector<cv::Point2d> blobs = dark_blobs(image);
    ASSERT_EQ(side->size(), 11u);
    double worst = 0.0;
    for (const MarkerDotTruth& dot : *side) {
      ASSERT_TRUE(dot.visible) << dot.pixel.transpose();
      worst = std::max(worst, nearest_blob_px(blobs, dot.pixel));
    }
    // 1 px: anti-aliased dots 14-23 px wide, 2.5 grey-level noise; perspective and lens
    // distortion move an ellipse's centroid from the projected centre by < 0.05 px.
    EXPECT_LT(worst, 1.0) << (side == &frame.left_dots ? "left" : "right");
  }
}

TEST(StereoRenderer, DotBehindTheShaftIsInvisibleAndNotInTheImage) {
  StereoRenderer& renderer = pitched_renderer();
  // Seen from about 57 degrees above its normal and a little to the side, the wrist-pitched
  // shaft passes between the lens and the plate's upper left corner.
  const Pose tip = tip_for_marker(renderer.instrument(), Vec3(0.0, 0.004, 0.050), 1.0, 0.4);
  const StereoFrame frame = renderer.render(tip);
  const std::vector<cv::Point2d> blobs = dark_blobs(frame.left_bgr);
  const Pose T_camera_marker = tip * renderer.instrument().T_D_M();
  // Something nearer than the dot within `radius_px` of its centre's pixel (the shaft).
  auto nearest_depth = [&](const MarkerDotTruth& dot, int radius_px) {
    float nearest = 1e9f;
    const int u = static_cast<int>(std::lround(dot.pixel.x()));
    const int v = static_cast<int>(std::lround(dot.pixel.y()));
    for (int dv = -radius_px; dv <= radius_px; ++dv) {
      for (int du = -radius_px; du <= radius_px; ++du) {
        const float z = frame.left_depth_m.at<float>(v + dv, u + du);
        if (du * du + dv * dv <= radius_px * radius_px && z > 0.0f) nearest = std::min(nearest, z);
      }
    }
    return nearest;
  };
  int hidden = 0, whole = 0;
  for (std::size_t i = 0; i < frame.left_dots.size(); ++i) {
    const MarkerDotTruth& dot = frame.left_dots[i];
    ASSERT_TRUE(scene().camera.left.in_image(dot.pixel));
    const double dot_z = (T_camera_marker * renderer.instrument().marker().dot_centres()[i]).z();
    if (!dot.visible) {
      ++hidden;
      EXPECT_GT(nearest_blob_px(blobs, dot.pixel), 3.0) << "hidden dot " << i << " was found";
      EXPECT_LT(nearest_depth(dot, 0), dot_z - 0.002) << "hidden dot " << i << ": no occluder";
    } else if (nearest_depth(dot, 15) > dot_z - 0.002) {
      // Entirely in view (no occluder within 15 px, more than a dot radius): its blob
      // must be where the truth says. Partly covered dots have shifted centroids.
      ++whole;
      EXPECT_LT(nearest_blob_px(blobs, dot.pixel), 1.0) << "visible dot " << i;
    }
  }
  EXPECT_GE(hidden, 1) << "the pose does not hide any dot: the test would prove nothing";
  EXPECT_GE(whole, 4);
}

TEST(StereoRenderer, TissueHidesABuriedTip) {
  StereoRenderer& renderer = plain_renderer();
  const Vec3 ray = scene().camera.left.back_project({360, 300});
  const auto surface_hit = scene().surface.intersect_camera(Vec3::Zero(), ray);
  ASSERT_TRUE(surface_hit.has_value());
  // The tip 3 mm inside the tissue along the line of sight, the probe coming in at a shallow
  // angle from the side (along x_T, 27 degrees into the tissue), so it surfaces ~6 mm away.
  const Eigen::Matrix3d r_ct = tissue_pose().linear();
  Pose tip = Pose::Identity();
  tip.linear() = rotation_aiming_z((r_ct * Vec3(1.0, 0.0, -0.5)).normalized());
  tip.translation() = *surface_hit + 0.003 * ray;
  const StereoFrame frame = renderer.render(tip);
  const auto pixel = scene().camera.left.project(tip.translation());
  ASSERT_TRUE(pixel.has_value());
  const int u = static_cast<int>(std::lround(pixel->x()));
  const int v = static_cast<int>(std::lround(pixel->y()));
  EXPECT_NEAR(frame.left_depth_m.at<float>(v, u), surface_hit->z(), 1e-4);
  EXPECT_LT(frame.left_depth_m.at<float>(v, u), tip.translation().z() - 0.001);
  // Above the surface the probe (grey) is seen, just off it the tissue (red).
  const cv::Vec3b seen = frame.left_bgr.at<cv::Vec3b>(v, u);
  EXPECT_GT(seen[2] - seen[0], 30) << "expected tissue colour, got " << seen;
}

TEST(StereoRenderer, RectifiedDisparityIsFxBaselineOverDepth) {
  const StereoFrame frame = plain_renderer().render_tissue_only();
  const StereoCamera& pair = scene().camera;
  auto rectify = [](const CameraInfo& info, const cv::Mat& raw) {
    const cv::Mat k(3, 3, CV_64F, const_cast<double*>(info.k.data()));
    const cv::Mat d(1, 5, CV_64F, const_cast<double*>(info.d.data()));
    const cv::Mat r(3, 3, CV_64F, const_cast<double*>(info.r.data()));
    const cv::Mat p(3, 4, CV_64F, const_cast<double*>(info.p.data()));
    cv::Mat map_x, map_y, out;
    cv::initUndistortRectifyMap(k, d, r, p.colRange(0, 3), raw.size(), CV_32FC1, map_x, map_y);
    cv::remap(raw, out, map_x, map_y, cv::INTER_LINEAR);
    cv::cvtColor(out, out, cv::COLOR_BGR2GRAY);
    return out;
  };
  const cv::Mat left = rectify(pair.left_info, frame.left_bgr);
  const cv::Mat right = rectify(pair.right_info, frame.right_bgr);
  const double fx = pair.left_info.p[0], cx = pair.left_info.p[2];
  const double fy = pair.left_info.p[5], cy = pair.left_info.p[6];
  const int half = 10, search = 8;
  double worst = 0.0;
  for (int v = 200; v <= 380; v += 45) {
    for (int u = 240; u <= 480; u += 60) {
      const Vec3 ray = Vec3((u - cx) / fx, (v - cy) / fy, 1.0).normalized();
      const auto hit = scene().surface.intersect_camera(Vec3::Zero(), ray);
      ASSERT_TRUE(hit.has_value());
      const double expected = fx * pair.baseline_m / hit->z();
      const int guess = static_cast<int>(std::lround(u - expected));
      const cv::Mat patch = left(cv::Rect(u - half, v - half, 2 * half + 1, 2 * half + 1));
      const cv::Mat strip = right(cv::Rect(guess - half - search, v - half,
                                           2 * (half + search) + 1, 2 * half + 1));
      cv::Mat score;
      cv::matchTemplate(strip, patch, score, cv::TM_CCOEFF_NORMED);
      cv::Point best;
      cv::minMaxLoc(score, nullptr, nullptr, nullptr, &best);
      ASSERT_GT(best.x, 0);
      ASSERT_LT(best.x, score.cols - 1);
      const float a = score.at<float>(0, best.x - 1), b = score.at<float>(0, best.x),
                  c = score.at<float>(0, best.x + 1);
      const double offset = 0.5 * (a - c) / (a - 2 * b + c);  // parabola through the peak
      const double measured = u - (guess - search + best.x + offset);
      worst = std::max(worst, std::abs(measured - expected));
    }
  }
  // 0.5 px: sub-pixel template matching on this texture is good to ~0.1 px; the rest is the
  // slant of the surface across the 21 px patch.
  EXPECT_LT(worst, 0.5) << "max |disparity - fx B / z| in px";
}

TEST(StereoRenderer, MotionBlurSmearsTheInstrumentOverTheExposure) {
  StereoRenderer& renderer = plain_renderer();
  const Pose close = tip_for_marker(renderer.instrument(), Vec3(0.004, -0.006, 0.050), 0.3);
  Pose open = close;
  open.translation().x() -= 3e-4;  // 0.3 mm during the exposure: ~5 px at 50 mm
  const StereoFrame sharp = renderer.render(close);
  const StereoFrame blurred = renderer.render(close, open);
  const std::vector<cv::Point2d> blobs = dark_blobs(blurred.left_bgr);
  const Pose T_open_marker = open * renderer.instrument().T_D_M();
  double worst = 0.0;
  for (std::size_t i = 0; i < blurred.left_dots.size(); ++i) {
    // The truth refers to the shutter closing.
    EXPECT_LT((blurred.left_dots[i].pixel - sharp.left_dots[i].pixel).norm(), 1e-9);
    const auto start = scene().camera.left.project(T_open_marker *
                                                   renderer.instrument().marker().dot_centres()[i]);
    ASSERT_TRUE(start.has_value());
    const Eigen::Vector2d middle = 0.5 * (*start + sharp.left_dots[i].pixel);
    ASSERT_GT((*start - sharp.left_dots[i].pixel).norm(), 4.0);
    worst = std::max(worst, nearest_blob_px(blobs, middle));
  }
  // A dot smeared evenly along a straight sweep has its centroid mid-sweep; 4 sub-poses
  // over ~5 px and the optics blur keep it there within 1 px (it would be 2.5 px off if
  // the image showed only the closing pose).
  EXPECT_LT(worst, 1.0) << "max |blurred dot centroid - mid-sweep| in px";
  EXPECT_GT(cv::norm(blurred.left_bgr, sharp.left_bgr, cv::NORM_L1) / sharp.left_bgr.total(), 0.5);
}

TEST(StereoRenderer, DeterministicForASeedAndNoisy) {
  StereoRendererConfig config;
  config.mesh_spacing_m = 1e-3;  // cheap: this test is about repeatability, not geometry
  const Instrument instrument(InstrumentConfig{}, scene().marker);
  StereoRenderer a(config, scene().camera, scene().surface, scene().texture, instrument);
  StereoRenderer b(config, scene().camera, scene().surface, scene().texture, instrument);
  const Pose tip = tip_for_marker(instrument, Vec3(0.0, 0.0, 0.05), 0.2);
  const StereoFrame fa = a.render(tip), fb = b.render(tip);
  EXPECT_EQ(cv::norm(fa.left_bgr, fb.left_bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.right_bgr, fb.right_bgr, cv::NORM_INF), 0.0);
  // The next frame has fresh noise of the configured strength (difference of two frames:
  // sigma * sqrt(2) = 3.5; clipped whites and the dark backdrop lower it a little).
  const StereoFrame next = a.render(tip);
  cv::Mat diff;
  cv::subtract(next.left_bgr, fa.left_bgr, diff, cv::noArray(), CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff.reshape(1), mean, stddev);
  EXPECT_NEAR(stddev[0], 2.5 * std::sqrt(2.0), 0.8);
}

TEST(StereoRenderer, DegeneratePosesRenderWithoutDots) {
  StereoRenderer& renderer = pitched_renderer();
  Pose behind = Pose::Identity();
  behind.translation() = Vec3(0.0, 0.0, -0.03);  // the whole instrument behind the lens
  Pose at_lens = Pose::Identity();  // the tip on the optical centre: crosses the near plane
  Pose far = Pose::Identity();
  far.translation() = Vec3(0.0, 0.0, 50.0);
  for (const Pose& pose : {behind, at_lens, far}) {
    const StereoFrame frame = renderer.render(pose);
    EXPECT_EQ(frame.left_bgr.size(), cv::Size(720, 576));
    for (const MarkerDotTruth& dot : frame.left_dots) EXPECT_FALSE(dot.visible);
  }
}

TEST(StereoRenderer, RejectsBadPosesAndConfig) {
  Pose nan_pose = Pose::Identity();
  nan_pose.translation().x() = std::nan("");
  EXPECT_THROW(plain_renderer().render(nan_pose), std::invalid_argument);
  Pose sheared = Pose::Identity();
  sheared.linear()(0, 1) = 0.2;
  EXPECT_THROW(plain_renderer().render(sheared), std::invalid_argument);
  StereoRendererConfig bad;
  bad.noise_sigma_grey = -1.0;
  try {
    StereoRenderer renderer(bad, scene().camera, scene().surface, scene().texture,
                            Instrument(InstrumentConfig{}, scene().marker));
    ADD_FAILURE() << "accepted a negative noise sigma";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("noise_sigma_grey"), std::string::npos);
  }
}

TEST(MacroTexture, DeterministicAndTexturedEverywhere) {
  MacroTextureConfig small;
  small.extent_x_m = small.extent_y_m = 0.01;
  const MacroTexture a(small), b(small);
  EXPECT_EQ(cv::norm(a.albedo_map(), b.albedo_map(), cv::NORM_INF), 0.0);
  small.seed = 4;
  EXPECT_GT(cv::norm(a.albedo_map(), MacroTexture(small).albedo_map(), cv::NORM_INF), 0.1);
  // Stereo needs contrast at matching-window scale everywhere: in 99% of the 0.5 mm windows
  // (~7 px at 60 mm) the grey albedo varies by more than the sensor noise (2.5 grey levels),
  // and in none is it flat (< 1 grey level).
  cv::Mat grey, mean, sq_mean;
  cv::cvtColor(scene().texture.albedo_bgr8(), grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  cv::blur(grey, mean, cv::Size(13, 13));
  cv::blur(grey.mul(grey), sq_mean, cv::Size(13, 13));
  const cv::Mat variance = sq_mean - mean.mul(mean);
  const cv::Mat inner = variance(cv::Rect(6, 6, variance.cols - 12, variance.rows - 12));
  std::vector<float> sorted(inner.begin<float>(), inner.end<float>());
  std::sort(sorted.begin(), sorted.end());
  EXPECT_GT(std::sqrt(sorted[sorted.size() / 100]), 2.5) << "1st percentile of window std";
  EXPECT_GT(std::sqrt(std::max(0.0f, sorted.front())), 1.0) << "flattest window std";
  const MacroTexture::Sample s = scene().texture.sample(0.0, 0.0);
  EXPECT_GT(s.bgr[2], s.bgr[0]) << "tissue is red";
}

}  // namespace
}  // namespace endoscan::sim
