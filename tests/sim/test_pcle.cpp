// Tests of the simulated endomicroscope: micro texture, fibre bundle honeycomb, renderer.
#include "endoscan/sim/fibre_bundle.hpp"
#include "endoscan/sim/micro_texture.hpp"
#include "endoscan/sim/pcle_renderer.hpp"
#include "endoscan/sim/surface.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>

namespace endoscan::sim {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kPixelUm = 0.8;

Surface flat_surface() {
  SurfaceConfig config;
  config.flat = true;
  return Surface(config, Pose::Identity());
}

/// Tip at (x, y) um over the flat surface, `gap_um` above it, looking straight down:
/// x_D = x_T, y_D = -y_T, z_D = -z_T.
Pose tip_over(double x_um, double y_um, double gap_um) {
  Pose T = Pose::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = Vec3(x_um, y_um, gap_um) * 1e-6;
  return T;
}

/// Where the pixels of tip_over(x, y, .) land, computed independently of the renderer.
PixelToTissue map_over(double x_um, double y_um) {
  PixelToTissue map;
  map.origin_um = {x_um - 149.5 * kPixelUm, y_um + 149.5 * kPixelUm};
  map.d_col_um = {kPixelUm, 0.0};
  map.d_row_um = {0.0, -kPixelUm};
  return map;
}

MicroTexture texture_of(TextureKind kind, std::uint32_t seed = 3) {
  MicroTextureConfig config;
  config.kind = kind;
  config.seed = seed;
  return MicroTexture(config);
}

cv::Mat disc_mask(double fraction, int size = 300) {
  cv::Mat mask(size, size, CV_8U, cv::Scalar(0));
  cv::circle(mask, cv::Point(size / 2, size / 2), static_cast<int>(fraction * size / 2), 255, -1);
  return mask;
}

double ncc(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa, mask);
  cv::meanStdDev(b, mb, sb, mask);
  cv::Mat prod = (a - ma[0]).mul(b - mb[0]);
  return cv::mean(prod, mask)[0] / (sa[0] * sb[0]);
}

cv::Mat to_float(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  return f;
}

/// Frame with the honeycomb divided out (a flat-field, as real systems do with a background
/// image), then low-passed.
cv::Mat flat_field(const cv::Mat& frame, const FibreBundle& bundle, double offset_dn, double sigma_px) {
  cv::Mat f = to_float(frame) - offset_dn;
  cv::Mat r = cv::max(bundle.response(), 0.05);
  f = f / r;
  f.setTo(0, ~bundle.disc_mask());
  cv::GaussianBlur(f, f, cv::Size(0, 0), sigma_px);
  return f;
}

/// Nearest-neighbour spacing of a hexagonal honeycomb from the power spectrum of the central
/// 192x192 window, allowing for aliasing: at ~1.65 px the first-order ring (|b| = 2/(sqrt(3) a)
/// ~ 0.7 cycles/px) lies beyond Nyquist and shows folded. The lattice comes in domains of
/// random orientation, so the spectrum is a ring: for each candidate radius the mean power
/// along the folded ring (away from the texture's low frequencies) is scored; the best wins.
double measure_hex_spacing_px(const cv::Mat& image) {
  const int n = 192;
  cv::Mat f = to_float(image(cv::Rect(image.cols / 2 - n / 2, image.rows / 2 - n / 2, n, n)));
  cv::Mat low;
  cv::GaussianBlur(f, low, cv::Size(0, 0), 4.0);
  f = f / (low + 1e-3) - 1.0;
  cv::Mat window;
  cv::createHanningWindow(window, f.size(), CV_32F);
  f = f.mul(window);
  cv::Mat spectrum, planes[2], power;
  cv::dft(f, spectrum, cv::DFT_COMPLEX_OUTPUT);
  cv::split(spectrum, planes);
  cv::magnitude(planes[0], planes[1], power);
  power = power.mul(power);
  auto at = [&](double fx, double fy) {  // bilinear, periodic: folding is free
    const double u = (fx - std::floor(fx)) * n, v = (fy - std::floor(fy)) * n;
    const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
    const double du = u - u0, dv = v - v0;
    auto p = [&](int x, int y) { return power.at<float>(y % n, x % n); };
    return (1 - du) * (1 - dv) * p(u0, v0) + du * (1 - dv) * p(u0 + 1, v0) + (1 - du) * dv * p(u0, v0 + 1) +
           du * dv * p(u0 + 1, v0 + 1);
  };
  double best_score = -1.0, best_radius = 0.0;
  for (int step = 0; step <= 770; ++step) {  // radius 0.385 .. 1.155: spacings 3.0 .. 1.0 px
    const double radius = 0.385 + 0.001 * step;
    double score = 0.0;
    int samples = 0;
    for (int k = 0; k < 720; ++k) {
      const double fx = radius * std::cos(k * kPi / 720), fy = radius * std::sin(k * kPi / 720);
      // Where the ring folds onto low frequencies the tissue texture dominates: skip those.
      if (std::hypot(fx - std::round(fx), fy - std::round(fy)) < 0.2) continue;
      score += at(fx, fy);
      ++samples;
    }
    score /= std::max(samples, 1);
    if (score > best_score) {
      best_score = score;
      best_radius = radius;
    }
  }
  return 2.0 / (std::sqrt(3.0) * best_radius);
}

/// The real bundle background image scaled so its disc is 300 px across, centred.
cv::Mat real_bundle_at_300px(const std::string& file, double disc_px, double cx, double cy) {
  cv::Mat image = cv::imread(std::string(ENDOSCAN_SHARED_DIR) + "/data/fibre-bundle/" + file, cv::IMREAD_GRAYSCALE);
  if (image.empty()) return {};
  const double k = 300.0 / disc_px;
  cv::Mat small;
  cv::resize(image, small, cv::Size(), k, k, cv::INTER_AREA);
  return small(cv::Rect(static_cast<int>(cx * k) - 150, static_cast<int>(cy * k) - 150, 300, 300)).clone();
}

double honeycomb_cv(const cv::Mat& image) {
  cv::Mat f = to_float(image), low;
  cv::GaussianBlur(f, low, cv::Size(0, 0), 4.0);
  cv::Scalar mean, sd;
  cv::meanStdDev(f / (low + 1e-3), mean, sd, disc_mask(0.7));
  return sd[0];
}

// ---------------------------------------------------------------------------------------
// MicroTexture

TEST(MicroTexture, RenderMatchesPointValuesForEveryKind) {
  for (TextureKind kind : {TextureKind::fibrous, TextureKind::cellular, TextureKind::grid}) {
    const MicroTexture texture = texture_of(kind);
    PixelToTissue map;  // rotated, skewed and far from the origin: no special alignment
    map.origin_um = {-950.0, 480.0};
    map.d_col_um = {0.7, 0.3};
    map.d_row_um = {-0.25, 0.75};
    cv::Mat image;
    texture.render(map, cv::Size(120, 90), image);
    std::mt19937 rng(5);
    double worst = 0.0;
    for (int i = 0; i < 400; ++i) {
      const int c = static_cast<int>(rng() % 120), r = static_cast<int>(rng() % 90);
      const Eigen::Vector2d p = map.at(c, r);
      const double v = texture.value(p.x(), p.y());
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
      worst = std::max(worst, std::abs(v - image.at<float>(r, c)));
    }
    // render() stores float: equal to value() up to float rounding.
    EXPECT_LT(worst, 1e-6) << to_string(kind);
  }
}

TEST(MicroTexture, DeterministicForASeedAndDifferentForAnother) {
  const MicroTexture a = texture_of(TextureKind::fibrous, 11), b = texture_of(TextureKind::fibrous, 11);
  const MicroTexture c = texture_of(TextureKind::fibrous, 12);
  cv::Mat ia, ib, ic;
  a.render(map_over(0, 0), {300, 300}, ia);
  b.render(map_over(0, 0), {300, 300}, ib);
  c.render(map_over(0, 0), {300, 300}, ic);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  EXPECT_LT(std::abs(ncc(ia, ic, disc_mask(1.0))), 0.3);
}

TEST(MicroTexture, ContinuousAtMicrometreScaleAndNotTiled) {
  for (TextureKind kind : {TextureKind::fibrous, TextureKind::cellular}) {
    const MicroTexture texture = texture_of(kind);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> where(-15000.0, 15000.0);
    double step_sum = 0.0;
    for (int i = 0; i < 2000; ++i) {
      const double x = where(rng), y = where(rng);
      step_sum += std::abs(texture.value(x + 0.1, y) - texture.value(x, y));
    }
    // 0.1 um steps change the value by a few per cent at most on average: no pixel noise.
    EXPECT_LT(step_sum / 2000, 0.02) << to_string(kind);
    // Far-apart windows are unrelated (a repeating tile would correlate at its period).
    cv::Mat ref, other;
    texture.render(map_over(0, 0), {300, 300}, ref);
    for (double offset_um : {240.0, 1000.0, 4096.0, 10000.0}) {
      texture.render(map_over(offset_um, 0.0), {300, 300}, other);
      EXPECT_LT(std::abs(ncc(ref, other, disc_mask(1.0))), 0.3) << to_string(kind) << " at " << offset_um;
    }
  }
}

TEST(MicroTexture, FibrousHasFibresAndCellularHasCellsOfTheStatedSize) {
  // Fibrous: a good share of the field is fibre (bright), the rest background.
  cv::Mat fibres;
  texture_of(TextureKind::fibrous).render(map_over(0, 0), {300, 300}, fibres);
  const double fibre_fraction = cv::countNonZero(fibres > 0.3) / 90000.0;
  EXPECT_GT(fibre_fraction, 0.1);
  EXPECT_LT(fibre_fraction, 0.9);
  // Cellular: the autocorrelation of the membrane pattern falls to its first minimum within
  // half a cell: cells of 10-25 um mean a first zero crossing at ~4-12 um.
  cv::Mat cells;
  texture_of(TextureKind::cellular).render(map_over(0, 0), {300, 300}, cells);
  const cv::Rect centre(50, 50, 200, 200);
  int zero_px = 0;
  for (int shift = 1; shift < 40 && zero_px == 0; ++shift) {
    if (ncc(cells(centre), cells(centre + cv::Point(shift, 0)), cv::Mat()) < 0.0) zero_px = shift;
  }
  EXPECT_GE(zero_px * kPixelUm, 3.0);
  EXPECT_LE(zero_px * kPixelUm, 14.0);
}

TEST(MicroTexture, GridPhantomHasItsGeometry) {
  MicroTextureConfig config;
  config.kind = TextureKind::grid;
  const MicroTexture texture(config);
  const GridConfig& g = config.grid;
  for (long i = -3; i <= 3; ++i) {
    const Eigen::Vector2d hole = g.hole_centre_um(i, -i);
    EXPECT_NEAR(texture.value(hole.x(), hole.y()), g.hole_level, 1e-9);
    EXPECT_NEAR(texture.value(hole.x() + 0.45 * g.hole_diameter_um, hole.y()), g.hole_level, 1e-9);
    // On a line (far from the hole) and on bare paper between line and hole.
    EXPECT_NEAR(texture.value(g.origin_x_um + i * g.pitch_um, hole.y() + 300.0), g.line_level, 1e-9);
    EXPECT_GE(texture.value(hole.x() + 0.5 * g.hole_diameter_um + 100.0, hole.y()), g.paper_base - 1e-9);
  }
}

TEST(MicroTexture, BadConfigurationNamesTheField) {
  MicroTextureConfig config;
  config.fibrous.width_min_um = 30.0;  // > width_max_um
  try {
    MicroTexture texture(config);
    FAIL() << "accepted width_min_um > width_max_um";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fibrous.width_min_um"), std::string::npos) << e.what();
  }
  config = {};
  config.kind = TextureKind::cellular;
  config.cellular.pit_radius_max_um = 60.0;
  EXPECT_THROW(MicroTexture{config}, std::invalid_argument);
  EXPECT_THROW(texture_kind_from_string("marble"), std::invalid_argument);
  EXPECT_THROW(MicroTexture().value(std::nan(""), 0.0), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// FibreBundle

TEST(FibreBundle, CoreCountAndDiscMatchTheConfiguration) {
  const FibreBundle bundle;
  // +-10 % of the nominal 30,000 (the brief); the lattice is built to the count, so this
  // catches a broken density, domain fill or disc cut.
  EXPECT_NEAR(static_cast<double>(bundle.core_count()), 30000.0, 3000.0);
  EXPECT_NEAR(bundle.core_spacing_px(), 1.65, 0.02);
  const cv::Mat& r = bundle.response();
  EXPECT_NEAR(cv::mean(r, disc_mask(0.5))[0], 1.0, 1e-3);
  cv::Mat outside = ~disc_mask(1.02);
  EXPECT_LT(cv::mean(r, outside)[0], 1e-3);
  for (const FibreCore& core : bundle.cores()) {
    ASSERT_LT(std::hypot(core.x_px - 149.5, core.y_px - 149.5), 150.0);
  }
}

TEST(FibreBundle, SpacingMeasurementRecoversTheRealBundle) {
  // Validates the aliasing-aware measurement on real data: the PyFibreBundle background image
  // has a 893 px disc and a 5.12-5.18 px spacing (FRAME_SERVER.md), i.e. 1.72-1.74 px at 300 px.
  const cv::Mat real = real_bundle_at_300px("tissue_paper_back.tif", 892.7, 514.9, 488.1);
  ASSERT_FALSE(real.empty()) << "missing " ENDOSCAN_SHARED_DIR "/data/fibre-bundle/tissue_paper_back.tif";
  EXPECT_NEAR(measure_hex_spacing_px(real), 1.73, 0.09);  // +-5 %
}

TEST(FibreBundle, FrameSpectrumShowsTheChosenSpacing) {
  const Surface surface = flat_surface();
  PcleRenderer renderer({}, surface, texture_of(TextureKind::fibrous));
  const cv::Mat frame = renderer.render(tip_over(0, 0, 0));
  const double spacing = measure_hex_spacing_px(frame);
  const double chosen = renderer.bundle().core_spacing_px();
  EXPECT_NEAR(spacing, chosen, 0.15 * chosen);  // the brief's +-15 %
  // The count the measured spacing implies for the 300 px disc: +-10 % of 30,000 needs the
  // spacing within ~5 %, so this is the tighter check.
  const double implied = 2.0 * kPi * 150.0 * 150.0 / (std::sqrt(3.0) * spacing * spacing);
  EXPECT_NEAR(implied, 30000.0, 3000.0);
}

TEST(FibreBundle, HoneycombContrastLooksLikeTheRealBundles) {
  const cv::Mat back = real_bundle_at_300px("tissue_paper_back.tif", 892.7, 514.9, 488.1);
  const cv::Mat bundle1 = real_bundle_at_300px("bundle1.tif", 899.6, 654.8, 485.3);
  ASSERT_FALSE(back.empty());
  ASSERT_FALSE(bundle1.empty());
  const double low = std::min(honeycomb_cv(back), honeycomb_cv(bundle1));
  const double high = std::max(honeycomb_cv(back), honeycomb_cv(bundle1));
  const double simulated = honeycomb_cv(FibreBundle().response());
  // The two real images (0.085 blurrier relay, 0.20 sharper) bracket the simulation.
  EXPECT_GT(simulated, low);
  EXPECT_LT(simulated, high);
}

TEST(FibreBundle, BadConfigurationNamesTheField) {
  FibreBundleConfig config;
  config.core_count = 5;
  try {
    FibreBundle bundle(config);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("core_count"), std::string::npos);
  }
  config = {};
  config.vignetting = 1.5;
  EXPECT_THROW(FibreBundle{config}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// PcleRenderer

class PcleRendering : public ::testing::Test {
 protected:
  /// The tissue's shift in the flat-fielded image centre (phase correlation, px) from the tip
  /// in contact at (500, 500) um (frame 1) to the tip at `to_um` (frame `to_index`).
  static cv::Point2d image_shift(PcleRenderer& renderer, cv::Point2d to_um, std::uint64_t to_index) {
    const cv::Rect centre(60, 60, 180, 180);
    auto content = [&](cv::Point2d at_um, std::uint64_t index) {
      return flat_field(renderer.render(tip_over(at_um.x, at_um.y, 0), Vec3::Zero(), index), renderer.bundle(), 6.0,
                        1.0)(centre).clone();
    };
    cv::Mat window;
    cv::createHanningWindow(window, centre.size(), CV_32F);
    return cv::phaseCorrelate(content({500, 500}, 1), content(to_um, to_index), window);
  }

  Surface surface_ = flat_surface();
};

TEST_F(PcleRendering, ContactDistanceAlongTheAxis) {
  PcleRenderer renderer({}, surface_, texture_of(TextureKind::fibrous));
  ProbeContact c = renderer.contact(tip_over(100, -50, 50));
  ASSERT_TRUE(c.surface_found);
  EXPECT_NEAR(c.distance_um, 50.0, 1e-3);
  EXPECT_FALSE(c.in_contact);
  EXPECT_NEAR((c.point_tissue - Vec3(100e-6, -50e-6, 0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((c.normal_tissue - Vec3::UnitZ()).norm(), 0.0, 1e-6);
  c = renderer.contact(tip_over(0, 0, -30));  // pushed 30 um into the tissue
  ASSERT_TRUE(c.surface_found);
  EXPECT_NEAR(c.distance_um, -30.0, 1e-3);
  EXPECT_TRUE(c.in_contact);
  // Tilted by 30 degrees about x_D: the distance along z_D is gap / cos(30).
  Pose tilted = tip_over(0, 0, 200);
  tilted.linear() = tilted.linear() * Eigen::AngleAxisd(kPi / 6, Vec3::UnitX()).toRotationMatrix();
  c = renderer.contact(tilted);
  ASSERT_TRUE(c.surface_found);
  EXPECT_NEAR(c.distance_um, 200.0 / std::cos(kPi / 6), 1e-3);
  EXPECT_NEAR(c.incidence_rad, kPi / 6, 1e-6);
  // Looking away from the tissue, and beyond the patch.
  Pose away = tip_over(0, 0, 200);
  away.linear() = Eigen::Matrix3d::Identity();
  EXPECT_FALSE(renderer.contact(away).surface_found);
  EXPECT_FALSE(renderer.contact(tip_over(30000, 0, 50)).surface_found);
  Pose bad = tip_over(0, 0, 10);
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(renderer.contact(bad), std::invalid_argument);
}

TEST_F(PcleRendering, FrameMatchesTheTextureUnderTheTip) {
  for (TextureKind kind : {TextureKind::fibrous, TextureKind::cellular}) {
    const MicroTexture texture = texture_of(kind);
    PcleRenderer renderer({}, surface_, texture);
    const double x = 1234.0, y = -2345.0;
    const cv::Mat frame = flat_field(renderer.render(tip_over(x, y, 0)), renderer.bundle(), 6.0, 2.0);
    cv::Mat here, away;
    texture.render(map_over(x, y), {300, 300}, here);
    texture.render(map_over(x + 100.0, y), {300, 300}, away);
    // Same low-pass as the frame: optics (2.5 um FWHM = 1.33 px sigma) then 2 px.
    for (cv::Mat* m : {&here, &away}) cv::GaussianBlur(*m, *m, cv::Size(0, 0), std::hypot(1.33, 2.0));
    const cv::Mat mask = disc_mask(0.9);
    // Strong match where the tip is; the 100 um neighbour is a different patch of texture
    // (features are 5-25 um), so it correlates no better than chance.
    EXPECT_GT(ncc(frame, here, mask), 0.8) << to_string(kind);
    EXPECT_LT(std::abs(ncc(frame, away, mask)), 0.3) << to_string(kind);
  }
}

TEST_F(PcleRendering, MovingTheTipShiftsTheImageByTheRightNumberOfPixels) {
  PcleRenderer renderer({}, surface_, texture_of(TextureKind::cellular));
  // +24 um along x_D = 30 px: tissue features move 30 px toward lower columns.
  const cv::Point2d along_x = image_shift(renderer, {524, 500}, 2);
  EXPECT_NEAR(along_x.x, -30.0, 0.5);
  EXPECT_NEAR(along_x.y, 0.0, 0.5);
  // +12 um along y_D (= -y_T here) = 15 px: features move toward lower rows.
  const cv::Point2d along_y = image_shift(renderer, {500, 488}, 3);
  EXPECT_NEAR(along_y.x, 0.0, 0.5);
  EXPECT_NEAR(along_y.y, -15.0, 0.5);
}

TEST_F(PcleRendering, ImageRotationTurnsTheMotionInTheImage) {
  PcleRendererConfig config;
  config.image_rotation_deg = 30.0;
  PcleRenderer renderer(config, surface_, texture_of(TextureKind::cellular));
  // +24 um along x_D = 30 px. The frame centre moves by Rz(-30 deg) (30, 0) = (26.0, -15.0) px
  // in the image (the mosaicker's T_D^I = Rz(30 deg) maps that back onto x_D); the tissue
  // features move the opposite way.
  const cv::Point2d along_x = image_shift(renderer, {524, 500}, 2);
  EXPECT_NEAR(along_x.x, -30.0 * std::cos(kPi / 6), 0.5);
  EXPECT_NEAR(along_x.y, 30.0 * std::sin(kPi / 6), 0.5);
  // +12 um along y_D (= -y_T here) = 15 px: the centre moves by Rz(-30 deg) (0, 15) = (7.5, 13.0).
  const cv::Point2d along_y = image_shift(renderer, {500, 488}, 3);
  EXPECT_NEAR(along_y.x, -15.0 * std::sin(kPi / 6), 0.5);
  EXPECT_NEAR(along_y.y, -15.0 * std::cos(kPi / 6), 0.5);
  // The honeycomb is the bundle's, not the tissue's: it does not turn with the knob.
  PcleRenderer straight({}, surface_, texture_of(TextureKind::cellular));
  EXPECT_EQ(cv::norm(renderer.bundle().response(), straight.bundle().response(), cv::NORM_INF), 0.0);
  config.image_rotation_deg = 181.0;
  EXPECT_THROW(PcleRenderer(config, surface_, MicroTexture()), std::invalid_argument);
}

TEST_F(PcleRendering, OpticalSectioningDarkensFramesOffTheSurface) {
  PcleRenderer renderer({}, surface_, texture_of(TextureKind::fibrous));
  const cv::Mat disc = disc_mask(0.95);
  auto signal = [&](double gap_um) { return cv::mean(renderer.render(tip_over(0, 0, gap_um)), disc)[0] - 6.0; };
  const double contact = signal(0.0);
  ASSERT_GT(contact, 30.0);
  // Lorentzian axial response, FWHM 20 um: half signal at 10 um, ~1 % at 100 um.
  EXPECT_NEAR(signal(10.0) / contact, 0.5, 0.1);
  EXPECT_LT(signal(100.0) / contact, 0.05);
  // The dark frame is still noisy: read noise is there.
  cv::Scalar mean, sd;
  cv::meanStdDev(renderer.render(tip_over(0, 0, 1000.0)), mean, sd, ~disc_mask(1.05));
  EXPECT_NEAR(mean[0], 6.0, 0.2);
  EXPECT_NEAR(sd[0], 1.5, 0.3);
}

TEST_F(PcleRendering, ExcessPressureDegradesTheImage) {
  PcleRenderer renderer({}, surface_, texture_of(TextureKind::cellular));
  const cv::Mat disc = disc_mask(0.9);
  auto contrast = [&](double gap_um) {
    cv::Mat s;
    renderer.render_signal(tip_over(0, 0, gap_um), Vec3::Zero(), s);
    cv::Scalar mean, sd;
    cv::meanStdDev(s, mean, sd, disc);
    return sd[0] / mean[0];
  };
  const double light = contrast(-20.0);  // within the tolerated indentation
  EXPECT_NEAR(light, contrast(0.0), 1e-6);
  // 150 um in, 100 um past the threshold: contrast x exp(-1) and 5 um extra blur.
  EXPECT_LT(contrast(-150.0), 0.5 * light);
}

TEST_F(PcleRendering, MotionSmearsAlongTheMotion) {
  PcleRendererConfig config;
  config.line_scan_skew = false;  // isolate the smear
  PcleRenderer renderer(config, surface_, texture_of(TextureKind::cellular));
  auto anisotropy = [&](const Vec3& velocity) {
    cv::Mat s, gx, gy;
    renderer.render_signal(tip_over(0, 0, 0), velocity, s);
    cv::Sobel(s, gx, CV_32F, 1, 0);
    cv::Sobel(s, gy, CV_32F, 0, 1);
    const cv::Mat disc = disc_mask(0.8);
    // Gradient energy: a blur keeps the total variation of a step but not its energy.
    return cv::mean(gx.mul(gx), disc)[0] / cv::mean(gy.mul(gy), disc)[0];
  };
  const double still = anisotropy(Vec3::Zero());
  EXPECT_NEAR(still, 1.0, 0.25);  // isotropic texture
  // 4 mm/s along x_T (= x_D) for the 2 ms line exposure: an 8 um = 10 px smear along x,
  // against ~3 px features: most of the x gradient energy goes.
  EXPECT_LT(anisotropy(Vec3(4e-3, 0, 0)), 0.5 * still);
  EXPECT_GT(anisotropy(Vec3(0, 4e-3, 0)), 2.0 * still);
}

TEST_F(PcleRendering, LineScanRowsSeeTheTipAtTheirOwnTime) {
  PcleRenderer renderer({}, surface_, texture_of(TextureKind::fibrous));
  const auto still = renderer.geometry(tip_over(0, 0, 0));
  const auto moving = renderer.geometry(tip_over(0, 0, 0), Vec3(2e-3, 0, 0));
  ASSERT_TRUE(still && moving);
  // 2 mm/s over one row period (1 / (80 Hz * 300)) = 0.0833 um of x per row.
  EXPECT_NEAR(moving->map.d_row_um.x() - still->map.d_row_um.x(), 2e3 / (80.0 * 300.0), 1e-9);
  // The middle of the frame is the exposure midpoint: it sees the tip where the pose says.
  const Eigen::Vector2d mid_still = still->map.at(149.5, 149.5), mid_moving = moving->map.at(149.5, 149.5);
  EXPECT_NEAR((mid_still - mid_moving).norm(), 0.0, 1e-9);
}

TEST_F(PcleRendering, RepeatableForASeedAndFrameIndex) {
  const MicroTexture texture = texture_of(TextureKind::fibrous);
  PcleRenderer a({}, surface_, texture), b({}, surface_, texture);
  const Pose pose = tip_over(10, 20, 2);
  const cv::Mat fa = a.render(pose, Vec3::Zero(), 7);
  EXPECT_EQ(cv::norm(fa, b.render(pose, Vec3::Zero(), 7), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa, a.render(pose, Vec3::Zero(), 7), cv::NORM_INF), 0.0);  // history-free
  EXPECT_GT(cv::norm(fa, a.render(pose, Vec3::Zero(), 8), cv::NORM_L1), 0.0);  // fresh noise
  PcleRendererConfig other;
  other.seed = 2;
  PcleRenderer c(other, surface_, texture);
  EXPECT_GT(cv::norm(fa, c.render(pose, Vec3::Zero(), 7), cv::NORM_L1), 0.0);
}

TEST_F(PcleRendering, CurvedTissueAndTiltedProbeStillRender) {
  const Surface kidney(SurfaceConfig{}, Pose::Identity());
  PcleRenderer renderer({}, kidney, texture_of(TextureKind::fibrous));
  // Tip 0 um from the surface along its normal at (3 mm, 2 mm), tilted 20 degrees off it.
  const double x = 3e-3, y = 2e-3;
  const Vec3 n = kidney.normal(x, y);
  Pose T = Pose::Identity();
  T.linear() = rotation_aiming_z(-n) * Eigen::AngleAxisd(0.35, Vec3::UnitX()).toRotationMatrix();
  T.translation() = Vec3(x, y, kidney.height(x, y));
  const ProbeContact c = renderer.contact(T);
  ASSERT_TRUE(c.surface_found);
  EXPECT_NEAR(c.distance_um, 0.0, 0.1);
  EXPECT_NEAR(c.incidence_rad, 0.35, 0.01);
  const cv::Mat frame = renderer.render(T);
  ASSERT_EQ(frame.type(), CV_8UC1);
  ASSERT_EQ(frame.size(), cv::Size(300, 300));
  // In contact at the centre (the tilt leaves the outer rows slightly defocused).
  EXPECT_GT(cv::mean(frame, disc_mask(0.5))[0], 20.0);
}

TEST_F(PcleRendering, BadConfigurationNamesTheField) {
  PcleRendererConfig config;
  config.depth_of_field_um = 0.0;
  try {
    PcleRenderer renderer(config, surface_, MicroTexture());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("depth_of_field_um"), std::string::npos);
  }
  config = {};
  config.line_exposure_s = 1.0;  // longer than a frame
  EXPECT_THROW(PcleRenderer(config, surface_, MicroTexture()), std::invalid_argument);
  PcleRenderer renderer({}, surface_, MicroTexture());
  EXPECT_THROW(renderer.render(tip_over(0, 0, 0), Vec3(std::nan(""), 0, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace endoscan::sim
