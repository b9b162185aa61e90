#include "endoscan/sim/stereo_renderer.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace endoscan::sim {
namespace {
using Canvas = StereoRenderer::View;
using Triangle3 = std::array<Vec3, 3>;

constexpr int kCanvasMargin_px = 3;        // beyond the undistorted border, for bilinear taps
constexpr double kEdgeOnCosine = 1e-9;     // triangles seen exactly edge-on cover no pixel
constexpr double kSpecularFloor = 1e-3;    // highlights dimmer than this are skipped
constexpr double kDepthBlendLimit_m = 2.5e-4;  // larger bilinear/nearest gaps = depth edge
// Sensor noise comes from a table of N(0, sigma) draws (std::mt19937, seeded) read from a
// random offset per image row: fresh normal draws for 2.5 M channel values would cost ~30 ms
// a pair. Two rows share noise only if their offsets fall within a row of each other
// (p ~ 1e-3), and then shifted, never at the same pixel.
constexpr int kNoiseTableSize = 1 << 22;
constexpr double kRotationTolerance = 1e-6;
constexpr double kOcclusionEpsilon = 1e-7;  // relative: the dot's own face is not an occluder

struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
};

/// The canvas pixels a triangle may cover: clip it to z >= near (a triangle clipped by one
/// plane has at most 4 corners), project, bound.
PixelBox triangle_box(const Canvas& c, const Triangle3& p, double near) {
  std::array<Vec3, 4> polygon;
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3& a = p[i];
    const Vec3& b = p[(i + 1) % 3];
    if (a.z() >= near) polygon[n++] = a;
    if ((a.z() >= near) != (b.z() >= near)) {
      polygon[n++] = a + (near - a.z()) / (b.z() - a.z()) * (b - a);
    }
  }
  if (n == 0) return {};
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (int i = 0; i < n; ++i) {
    const double u = c.fx * polygon[i].x() / polygon[i].z() + c.cx;
    const double v = c.fy * polygon[i].y() / polygon[i].z() + c.cy;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  // Pixel centres are integers: sample those inside [u0, u1] x [v0, v1].
  return {std::max(0, static_cast<int>(std::ceil(std::max(u0, -1.0)))),
          std::max(0, static_cast<int>(std::ceil(std::max(v0, -1.0)))),
          std::min(c.width - 1, static_cast<int>(std::floor(std::min(u1, 1e6)))),
          std::min(c.height - 1, static_cast<int>(std::floor(std::min(v1, 1e6))))};
}

/// Narrows [x0, x1] to where all alpha_i(x) = start_i + x step_i can be >= 0 (one pixel of
/// slack each side; the per-pixel test decides), so long thin triangles (cylinder facets)
/// cost their area, not their bounding box. False if the row misses the triangle.
bool row_span(const Vec3& start, const Vec3& step, int& x0, int& x1) {
  double lo = x0;
  double hi = x1;
  for (int i = 0; i < 3; ++i) {
    if (step[i] > 0.0) {
      lo = std::max(lo, -start[i] / step[i] - 1.0);
    } else if (step[i] < 0.0) {
      hi = std::min(hi, -start[i] / step[i] + 1.0);
    } else if (start[i] < 0.0) {
      return false;
    }
  }
  if (!(lo <= hi)) return false;
  x0 = static_cast<int>(std::ceil(lo));
  x1 = static_cast<int>(std::floor(hi));
  return x0 <= x1;
}

/// Homogeneous rasterisation (Olano & Greer): for the pixel ray r = K^-1 (u, v, 1), the
/// coefficients a = [p0 p1 p2]^-1 r are linear in (u, v); the ray meets the triangle iff all
/// are >= 0, at depth z = 1 / sum(a), with barycentric weights a * z (perspective-correct,
/// and valid for triangles crossing the near plane). `shade(x, y, weights)` runs for each
/// fragment that passes the z-test against `depth` (0 = empty); inclusive edges leave no
/// cracks between neighbouring triangles.
template <typename Shade>
void rasterise(const Canvas& c, const Triangle3& p, double near, bool cull, cv::Mat& depth,
               Shade&& shade) {
  const Vec3 normal = (p[1] - p[0]).cross(p[2] - p[0]);
  const double facing = normal.dot(p[0]);  // = det[p0 p1 p2]; < 0 when front-facing
  if (std::abs(facing) <= kEdgeOnCosine * normal.norm() * p[0].norm()) return;
  if (cull && facing >= 0.0) return;
  const PixelBox box = triangle_box(c, p, near);
  if (box.x0 > box.x1 || box.y0 > box.y1) return;
  Eigen::Matrix3d corners;
  corners << p[0], p[1], p[2];
  Eigen::Matrix3d k_inverse;
  k_inverse << 1.0 / c.fx, 0.0, -c.cx / c.fx, 0.0, 1.0 / c.fy, -c.cy / c.fy, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d a = corners.inverse() * k_inverse;
  const Vec3 step = a.col(0);
  for (int y = box.y0; y <= box.y1; ++y) {
    const Vec3 row_start = a * Vec3(0.0, y, 1.0);
    int x0 = box.x0;
    int x1 = box.x1;
    if (!row_span(row_start, step, x0, x1)) continue;
    Vec3 alpha = row_start + x0 * step;
    float* z_row = depth.ptr<float>(y);
    for (int x = x0; x <= x1; ++x, alpha += step) {
      if (alpha[0] < 0.0 || alpha[1] < 0.0 || alpha[2] < 0.0) continue;
      const double z = 1.0 / alpha.sum();
      if (!(z >= near) || (z_row[x] > 0.0f && z >= z_row[x])) continue;
      z_row[x] = static_cast<float>(z);
      shade(x, y, alpha * z);
    }
  }
}
}  // namespace

namespace {
/// A Blinn-Phong lobe x^shininess, evaluated only above the cut-off where it exceeds
/// kSpecularFloor; power-of-two exponents by repeated squaring, others by exp(s log x) with
/// log x from its series about 1 (within 1% there): it runs per instrument pixel.
struct Lobe {
  double shininess = 1.0;
  double cutoff = 0.0;
  int squarings = -1;  ///< log2(shininess) if that is an integer, else -1

  explicit Lobe(double s) : shininess(s), cutoff(std::pow(kSpecularFloor, 1.0 / s)) {
    const double log2_s = std::log2(s);
    if (std::abs(log2_s - std::round(log2_s)) < 1e-12) squarings = static_cast<int>(log2_s);
  }
  double operator()(double x) const {
    if (squarings >= 0) {
      for (int i = 0; i < squarings; ++i) x *= x;
      return x;
    }
    const double d = x - 1.0;
    return std::exp(shininess * (d - d * d * (0.5 - d / 3.0)));
  }
};

struct Material {
  cv::Vec3f albedo;
  double specular = 0.0;
  Lobe lobe;
};

// BGR albedo. The printed face is matte paper: no highlight.
const Material kShaftMaterial{{0.11f, 0.11f, 0.12f}, 0.6, Lobe(32.0)};
const Material kProbeMaterial{{0.33f, 0.33f, 0.31f}, 0.8, Lobe(64.0)};
const Material kAdapterMaterial{{0.76f, 0.78f, 0.78f}, 0.1, Lobe(8.0)};
const Material kMarkerWhite{{0.80f, 0.82f, 0.82f}, 0.0, Lobe(8.0)};
const cv::Vec3f kInkAlbedo{0.04f, 0.04f, 0.04f};

const Material& material_of(InstrumentMaterial m) {
  switch (m) {
    case InstrumentMaterial::kShaft: return kShaftMaterial;
    case InstrumentMaterial::kProbe: return kProbeMaterial;
    case InstrumentMaterial::kAdapter: return kAdapterMaterial;
    case InstrumentMaterial::kMarkerFace: return kMarkerWhite;
  }
  return kShaftMaterial;
}

/// Lambert + Blinn-Phong under the scope's light (a point source at `light`), with
/// inverse-square falloff; returns grey levels before the sensor clips them.
cv::Vec3f shade_point(const StereoRendererConfig& cfg, const Vec3& light, const Vec3& point,
                      Vec3 normal, const cv::Vec3f& albedo, double specular, const Lobe& lobe) {
  const Vec3 to_eye = -point / point.norm();
  if (normal.dot(to_eye) < 0.0) normal = -normal;  // the tissue's underside, silhouettes
  const Vec3 to_light_vec = light - point;
  const double distance2 = to_light_vec.squaredNorm();
  const Vec3 to_light = to_light_vec / std::sqrt(distance2);
  const double reference = cfg.light_reference_distance_m;
  const double irradiance = cfg.white_level * reference * reference / distance2;
  const double diffuse = std::max(0.0, normal.dot(to_light));
  cv::Vec3f colour = albedo * static_cast<float>(irradiance * (cfg.ambient +
                                                               (1.0 - cfg.ambient) * diffuse));
  if (cfg.specular && specular > 0.0 && diffuse > 0.0) {
    const Vec3 half = to_light + to_eye;
    const double n_h = normal.dot(half) / half.norm();
    if (n_h > lobe.cutoff) {
      const auto highlight = static_cast<float>(irradiance * specular * lobe(n_h));
      colour += cv::Vec3f(highlight, highlight, highlight);
    }
  }
  return colour;
}

void put_pixel(cv::Mat& bgr, const cv::Mat& gain, int x, int y, const cv::Vec3f& colour) {
  const float g = gain.at<float>(y, x);
  bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(colour[0] * g),
                                      cv::saturate_cast<uchar>(colour[1] * g),
                                      cv::saturate_cast<uchar>(colour[2] * g));
}
}  // namespace

namespace {
void require(bool ok, const std::string& field, const std::string& reason) {
  if (!ok) throw std::invalid_argument("stereo renderer: " + field + ": " + reason);
}

void validate(const StereoRendererConfig& c) {
  require(std::isfinite(c.mesh_spacing_m) && c.mesh_spacing_m >= 2e-5 && c.mesh_spacing_m <= 5e-3,
          "mesh_spacing_m", "must be in [2e-5, 5e-3] m");
  require(std::isfinite(c.near_clip_m) && c.near_clip_m > 0.0 && c.near_clip_m < 0.05,
          "near_clip_m", "must be in (0, 0.05) m");
  require(std::isfinite(c.light_reference_distance_m) && c.light_reference_distance_m > 0.0,
          "light_reference_distance_m", "must be > 0");
  require(std::isfinite(c.white_level) && c.white_level > 0.0 && c.white_level < 1e4,
          "white_level", "must be in (0, 1e4)");
  require(std::isfinite(c.ambient) && c.ambient >= 0.0 && c.ambient <= 1.0, "ambient",
          "must be in [0, 1]");
  require(std::isfinite(c.tissue_specular) && c.tissue_specular >= 0.0, "tissue_specular",
          "must be >= 0");
  require(std::isfinite(c.tissue_shininess) && c.tissue_shininess >= 1.0, "tissue_shininess",
          "must be >= 1");
  require(std::isfinite(c.vignetting) && c.vignetting >= 0.0 && c.vignetting <= 0.9,
          "vignetting", "must be in [0, 0.9]");
  require(std::isfinite(c.optics_blur_sigma_px) && c.optics_blur_sigma_px >= 0.0 &&
              c.optics_blur_sigma_px <= 10.0,
          "optics_blur_sigma_px", "must be in [0, 10]");
  require(std::isfinite(c.noise_sigma_grey) && c.noise_sigma_grey >= 0.0 &&
              c.noise_sigma_grey <= 40.0,
          "noise_sigma_grey", "must be in [0, 40]");
  require(c.motion_blur_samples >= 1 && c.motion_blur_samples <= 64, "motion_blur_samples",
          "must be in 1..64");
  require(std::isfinite(c.motion_blur_step_px) && c.motion_blur_step_px >= 0.1,
          "motion_blur_step_px", "must be >= 0.1");
}

void validate_pose(const Pose& pose, const std::string& name) {
  require(pose.matrix().allFinite(), name, "not finite");
  const Eigen::Matrix3d r = pose.linear();
  require((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < kRotationTolerance &&
              r.determinant() > 0.0,
          name, "rotation is not orthonormal");
}

/// A texture smaller than the tissue patch would smear its edge texels over the rest.
void validate_coverage(const MacroTextureConfig& texture, const SurfaceConfig& surface) {
  require(texture.extent_x_m >= surface.size_x && texture.extent_y_m >= surface.size_y,
          "texture.extent_x_m/extent_y_m", "smaller than the surface patch (size_x/size_y)");
}

std::vector<std::int8_t> make_noise_table(double sigma, std::mt19937& random) {
  std::vector<std::int8_t> table(kNoiseTableSize);
  std::normal_distribution<double> normal(0.0, sigma);
  for (auto& value : table) {
    value = static_cast<std::int8_t>(std::clamp(std::lround(normal(random)), -127L, 127L));
  }
  return table;
}
}  // namespace

StereoRenderer::StereoRenderer(const StereoRendererConfig& config, const StereoCamera& camera,
                               const Surface& surface, const MacroTexture& texture,
                               const Instrument& instrument)
    : config_(config),
      camera_(camera),
      surface_(surface),
      texture_(texture),
      instrument_(instrument),
      random_(config.seed) {
  validate(config_);
  validate_pose(camera_.T_left_right, "camera.T_left_right");
  // The views are pure translations of each other (make_stereo_camera's convention).
  require(camera_.T_left_right.linear().isIdentity(1e-12), "camera.T_left_right",
          "the right camera must be parallel to the left one");
  validate_coverage(texture_.config(), surface_.config());
  views_[0] = make_view(camera_.left, Vec3::Zero());
  views_[1] = make_view(camera_.right, camera_.T_left_right.translation());
  build_tissue_mesh();
  for (View& view : views_) render_background(view);
  if (config_.noise_sigma_grey > 0.0) {
    noise_table_ = make_noise_table(config_.noise_sigma_grey, random_);
  }
}

namespace {
/// The ideal-image bounds the lens's field covers: undistort every border pixel.
cv::Rect2d ideal_bounds(const CameraModel& camera) {
  const auto& c = camera.config();
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  auto visit = [&](double u, double v) {
    const Eigen::Vector2d n =
        camera.undistort({(u - c.cx_px) / c.fx_px, (v - c.cy_px) / c.fy_px});
    const double iu = c.fx_px * n.x() + c.cx_px;
    const double iv = c.fy_px * n.y() + c.cy_px;
    u0 = std::min(u0, iu), u1 = std::max(u1, iu), v0 = std::min(v0, iv), v1 = std::max(v1, iv);
  };
  for (int u = 0; u < c.width_px; ++u) visit(u, 0), visit(u, c.height_px - 1);
  for (int v = 0; v < c.height_px; ++v) visit(0, v), visit(c.width_px - 1, v);
  return {u0, v0, u1 - u0, v1 - v0};
}

cv::Mat distortion_map(const CameraModel& camera, const Canvas& canvas) {
  const auto& c = camera.config();
  cv::Mat map(c.height_px, c.width_px, CV_32FC2);
  for (int v = 0; v < c.height_px; ++v) {
    for (int u = 0; u < c.width_px; ++u) {
      const Eigen::Vector2d n =
          camera.undistort({(u - c.cx_px) / c.fx_px, (v - c.cy_px) / c.fy_px});
      map.at<cv::Vec2f>(v, u) = cv::Vec2f(static_cast<float>(canvas.fx * n.x() + canvas.cx),
                                          static_cast<float>(canvas.fy * n.y() + canvas.cy));
    }
  }
  return map;
}

/// Natural-looking vignetting: brightness falls quadratically with the distance from the
/// principal point, by `strength` at the raw image's farthest corner.
cv::Mat vignetting_gain(const Canvas& canvas, const CameraModelConfig& c, double strength) {
  const double corner = std::hypot(std::max(c.cx_px, c.width_px - c.cx_px),
                                   std::max(c.cy_px, c.height_px - c.cy_px));
  cv::Mat gain(canvas.height, canvas.width, CV_32F);
  for (int y = 0; y < canvas.height; ++y) {
    for (int x = 0; x < canvas.width; ++x) {
      const double r = std::hypot(x - canvas.cx, y - canvas.cy) / corner;
      gain.at<float>(y, x) = static_cast<float>(std::max(0.05, 1.0 - strength * r * r));
    }
  }
  return gain;
}
}  // namespace

StereoRenderer::View StereoRenderer::make_view(const CameraModel& camera,
                                               const Vec3& origin_left) const {
  const auto& c = camera.config();
  const cv::Rect2d bounds = ideal_bounds(camera);
  View view;
  view.camera = camera;
  view.origin_left = origin_left;
  view.light = 0.5 * camera_.T_left_right.translation() - origin_left;  // between the lenses
  const int pad_x = std::max(0, static_cast<int>(std::ceil(-bounds.x))) + kCanvasMargin_px;
  const int pad_y = std::max(0, static_cast<int>(std::ceil(-bounds.y))) + kCanvasMargin_px;
  view.fx = c.fx_px, view.fy = c.fy_px, view.cx = c.cx_px + pad_x, view.cy = c.cy_px + pad_y;
  view.width = static_cast<int>(std::ceil(bounds.br().x)) + pad_x + kCanvasMargin_px + 1;
  view.height = static_cast<int>(std::ceil(bounds.br().y)) + pad_y + kCanvasMargin_px + 1;
  const cv::Mat map = distortion_map(camera, view);
  cv::convertMaps(map, cv::noArray(), view.map_linear1, view.map_linear2, CV_16SC2, false);
  cv::Mat unused;
  cv::convertMaps(map, cv::noArray(), view.map_nearest, unused, CV_16SC2, true);
  view.gain = vignetting_gain(view, c, config_.vignetting);
  return view;
}

void StereoRenderer::build_tissue_mesh() {
  const Surface::Mesh mesh = surface_.mesh(config_.mesh_spacing_m);
  tissue_nx_ = mesh.nx;
  tissue_ny_ = mesh.ny;
  tissue_vertices_ = mesh.vertices_camera;
  tissue_xy_ = mesh.tissue_xy;
  tissue_normals_.clear();
  const Eigen::Matrix3d r = surface_.T_camera_tissue().linear();
  tissue_axis_x_ = r.col(0);
  tissue_axis_y_ = r.col(1);
  for (const Eigen::Vector2d& xy : tissue_xy_) {
    tissue_normals_.emplace_back(r * surface_.normal(xy.x(), xy.y()));
  }
}

namespace {
/// Shades tissue fragments: texture at the interpolated tissue (x, y), the interpolated
/// normal tilted by the texture's micro-relief.
struct TissueShader {
  const StereoRendererConfig& config;
  const MacroTexture& texture;
  const std::vector<Vec3>& normals;
  const std::vector<Eigen::Vector2d>& tissue_xy;
  Vec3 axis_x, axis_y;  ///< x_T and y_T in the view
  Lobe lobe;

  void operator()(Canvas& view, const std::array<int, 3>& ids, const Triangle3& p, int x, int y,
                  const Vec3& w) const {
    const Eigen::Vector2d xy =
        w[0] * tissue_xy[ids[0]] + w[1] * tissue_xy[ids[1]] + w[2] * tissue_xy[ids[2]];
    const Vec3 n = w[0] * normals[ids[0]] + w[1] * normals[ids[1]] + w[2] * normals[ids[2]];
    const MacroTexture::Sample s = texture.sample(xy.x(), xy.y());
    // Micro-relief z = h(x, y) + b(x, y) tilts the normal by -grad b.
    const Vec3 bumped = n.normalized() - s.slope[0] * axis_x - s.slope[1] * axis_y;
    const Vec3 point = w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
    put_pixel(view.background_bgr, view.gain, x, y,
              shade_point(config, view.light, point, bumped.normalized(), s.bgr,
                          config.tissue_specular * s.gloss, lobe));
  }
};

/// Shades instrument fragments; the marker face prints the dot pattern, anti-aliased over
/// the pixel's footprint on the plate (growing with distance and obliquity).
struct InstrumentShader {
  const StereoRendererConfig& config;
  const Marker& marker;
  const std::vector<Vec3>& normals;  ///< in the view
  Pose T_marker_view;
  double focal_px;

  void operator()(Canvas& view, const InstrumentMesh::Triangle& t, const Triangle3& p, int x,
                  int y, const Vec3& w) const {
    const Vec3 point = w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
    const Vec3 n =
        (w[0] * normals[t.v[0]] + w[1] * normals[t.v[1]] + w[2] * normals[t.v[2]]).normalized();
    const Material& m = material_of(t.material);
    cv::Vec3f albedo = m.albedo;
    if (t.material == InstrumentMaterial::kMarkerFace) {
      const double cosine = std::max(0.1, std::abs(n.dot(point.normalized())));
      const double footprint = point.z() / (focal_px * std::sqrt(cosine));
      const Vec3 q = T_marker_view * point;
      const auto ink = static_cast<float>(marker.ink(q.x(), q.y(), footprint));
      albedo = albedo * (1.0f - ink) + kInkAlbedo * ink;
    }
    put_pixel(view.canvas_bgr, view.gain, x, y,
              shade_point(config, view.light, point, n, albedo, m.specular, m.lobe));
  }
};
}  // namespace

void StereoRenderer::render_background(View& view) const {
  view.background_bgr.create(view.height, view.width, CV_8UC3);
  view.background_bgr.setTo(cv::Scalar(config_.backdrop_bgr[0], config_.backdrop_bgr[1],
                                       config_.backdrop_bgr[2]));
  view.background_depth = cv::Mat::zeros(view.height, view.width, CV_32F);
  const TissueShader shader{config_,        texture_,       tissue_normals_, tissue_xy_,
                            tissue_axis_x_, tissue_axis_y_, Lobe(config_.tissue_shininess)};
  auto draw = [&](const std::array<int, 3>& ids) {
    const Triangle3 p{tissue_vertices_[ids[0]] - view.origin_left,
                      tissue_vertices_[ids[1]] - view.origin_left,
                      tissue_vertices_[ids[2]] - view.origin_left};
    rasterise(view, p, config_.near_clip_m, false, view.background_depth,
              [&](int x, int y, const Vec3& w) { shader(view, ids, p, x, y, w); });
  };
  for (int j = 0; j + 1 < tissue_ny_; ++j) {
    for (int i = 0; i + 1 < tissue_nx_; ++i) {
      const int v00 = j * tissue_nx_ + i;
      draw({v00, v00 + 1, v00 + tissue_nx_ + 1});
      draw({v00, v00 + tissue_nx_ + 1, v00 + tissue_nx_});
    }
  }
}

void StereoRenderer::draw_instrument(View& view, const Pose& T_camera_tip) {
  const InstrumentMesh& mesh = instrument_.mesh();
  const Pose T_view_tip = Eigen::Translation3d(-view.origin_left) * T_camera_tip;
  instrument_vertices_.resize(mesh.vertices.size());
  instrument_normals_.resize(mesh.normals.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    instrument_vertices_[i] = T_view_tip * mesh.vertices[i];
    instrument_normals_[i] = T_view_tip.linear() * mesh.normals[i];
  }
  const InstrumentShader shader{config_, instrument_.marker(), instrument_normals_,
                                (T_view_tip * instrument_.T_D_M()).inverse(),
                                std::sqrt(view.fx * view.fy)};
  for (const InstrumentMesh::Triangle& t : mesh.triangles) {
    const Triangle3 p{instrument_vertices_[t.v[0]], instrument_vertices_[t.v[1]],
                      instrument_vertices_[t.v[2]]};
    rasterise(view, p, config_.near_clip_m, true, view.canvas_depth,
              [&](int x, int y, const Vec3& w) { shader(view, t, p, x, y, w); });
  }
}

cv::Rect StereoRenderer::instrument_rect(const View& view, const Pose& T_camera_tip) const {
  const Pose T_view_tip = Eigen::Translation3d(-view.origin_left) * T_camera_tip;
  const InstrumentMesh& mesh = instrument_.mesh();
  cv::Rect rect;
  for (const InstrumentMesh::Triangle& t : mesh.triangles) {
    const PixelBox box = triangle_box(view, {T_view_tip * mesh.vertices[t.v[0]],
                                             T_view_tip * mesh.vertices[t.v[1]],
                                             T_view_tip * mesh.vertices[t.v[2]]},
                                      config_.near_clip_m);
    if (box.x0 <= box.x1 && box.y0 <= box.y1) {
      rect |= cv::Rect(box.x0, box.y0, box.x1 - box.x0 + 1, box.y1 - box.y0 + 1);
    }
  }
  return rect;
}

void StereoRenderer::compose(View& view, const std::vector<Pose>& tip_poses) {
  if (!config_.cache_background) render_background(view);
  view.background_depth.copyTo(view.canvas_depth);
  view.background_bgr.copyTo(view.canvas_bgr);
  if (tip_poses.size() <= 1) {
    if (!tip_poses.empty()) draw_instrument(view, tip_poses.front());
    return;
  }
  // Only the region the instrument sweeps changes between sub-poses.
  cv::Rect swept;
  for (const Pose& pose : tip_poses) swept |= instrument_rect(view, pose);
  if (swept.empty()) return;
  view.accumulator.create(view.height, view.width, CV_32FC3);
  cv::Mat sum = view.accumulator(swept);
  sum.setTo(cv::Scalar::all(0));
  for (const Pose& pose : tip_poses) {
    view.background_depth(swept).copyTo(view.canvas_depth(swept));
    view.background_bgr(swept).copyTo(view.canvas_bgr(swept));
    draw_instrument(view, pose);
    cv::accumulate(view.canvas_bgr(swept), sum);
  }
  cv::Mat blurred = view.canvas_bgr(swept);
  sum.convertTo(blurred, CV_8UC3, 1.0 / static_cast<double>(tip_poses.size()));
  // The depth left in the canvas is the last sub-pose's: the shutter closing.
}

cv::Mat StereoRenderer::finish_image(const View& view) {
  cv::Mat ideal = view.canvas_bgr;
  if (config_.optics_blur_sigma_px > 0.0) {
    cv::GaussianBlur(view.canvas_bgr, ideal, cv::Size(0, 0), config_.optics_blur_sigma_px);
  }
  cv::Mat raw;
  cv::remap(ideal, raw, view.map_linear1, view.map_linear2, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  if (noise_table_.empty()) return raw;
  const int row_bytes = raw.cols * raw.channels();
  std::uniform_int_distribution<int> start(0, kNoiseTableSize - row_bytes);
  for (int y = 0; y < raw.rows; ++y) {
    uchar* row = raw.ptr<uchar>(y);
    const std::int8_t* noise = noise_table_.data() + start(random_);
    for (int i = 0; i < row_bytes; ++i) row[i] = cv::saturate_cast<uchar>(row[i] + noise[i]);
  }
  return raw;
}

cv::Mat StereoRenderer::left_depth() const {
  const View& view = views_[0];
  cv::Mat linear, nearest;
  cv::remap(view.canvas_depth, linear, view.map_linear1, view.map_linear2, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::remap(view.canvas_depth, nearest, view.map_nearest, cv::noArray(), cv::INTER_NEAREST,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  // Bilinear taps straddling a depth edge (or "nothing" = 0) invent depths: keep nearest there.
  for (int y = 0; y < linear.rows; ++y) {
    float* l = linear.ptr<float>(y);
    const float* n = nearest.ptr<float>(y);
    for (int x = 0; x < linear.cols; ++x) {
      if (n[x] == 0.0f || std::abs(l[x] - n[x]) > kDepthBlendLimit_m) l[x] = n[x];
    }
  }
  return linear;
}

namespace {
/// Whether the segment from the optical centre (the origin) to `target` passes through a
/// triangle of the mesh before reaching it (Moller-Trumbore, t in (0, 1)).
bool segment_blocked(const std::vector<Vec3>& vertices, const InstrumentMesh& mesh,
                     const Vec3& target) {
  for (const InstrumentMesh::Triangle& t : mesh.triangles) {
    const Vec3& v0 = vertices[t.v[0]];
    const Vec3 e1 = vertices[t.v[1]] - v0;
    const Vec3 e2 = vertices[t.v[2]] - v0;
    const Vec3 p = target.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-30) continue;
    const Vec3 s = -v0;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3 q = s.cross(e1);
    const double v = target.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double along = e2.dot(q) / det;
    if (along > kOcclusionEpsilon && along < 1.0 - kOcclusionEpsilon) return true;
  }
  return false;
}
}  // namespace

std::vector<MarkerDotTruth> StereoRenderer::dot_truth(const View& view,
                                                      const Pose& T_camera_tip) const {
  const Pose T_view_tip = Eigen::Translation3d(-view.origin_left) * T_camera_tip;
  const Pose T_view_marker = T_view_tip * instrument_.T_D_M();
  const InstrumentMesh& mesh = instrument_.mesh();
  std::vector<Vec3> vertices(mesh.vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) vertices[i] = T_view_tip * mesh.vertices[i];
  const Pose T_tissue_view =
      surface_.T_camera_tissue().inverse() * Eigen::Translation3d(view.origin_left);
  std::vector<MarkerDotTruth> truth;
  for (const Vec3& centre : instrument_.marker().dot_centres()) {
    const Vec3 p = T_view_marker * centre;
    const auto pixel = view.camera.project(p);
    MarkerDotTruth dot;
    if (pixel) dot.pixel = *pixel;
    const bool facing = T_view_marker.linear().col(2).dot(-p) > 0.0;
    dot.visible = pixel && view.camera.in_image(*pixel) && p.z() >= config_.near_clip_m &&
                  facing && !segment_blocked(vertices, mesh, p);
    if (dot.visible) {
      const Vec3 origin = T_tissue_view.translation();
      const Vec3 ray = T_tissue_view * p - origin;
      dot.visible = !surface_.intersect(origin, ray.normalized(), ray.norm()).has_value();
    }
    truth.push_back(dot);
  }
  return truth;
}

StereoFrame StereoRenderer::render_poses(const std::vector<Pose>& tip_poses,
                                         const Pose& T_camera_tip) {
  for (View& view : views_) compose(view, tip_poses);
  StereoFrame frame;
  frame.left_bgr = finish_image(views_[0]);
  frame.right_bgr = finish_image(views_[1]);
  frame.left_depth_m = left_depth();
  if (!tip_poses.empty()) {
    frame.left_dots = dot_truth(views_[0], T_camera_tip);
    frame.right_dots = dot_truth(views_[1], T_camera_tip);
  }
  return frame;
}

StereoFrame StereoRenderer::render(const Pose& T_camera_tip) {
  validate_pose(T_camera_tip, "T_camera_tip");
  return render_poses({T_camera_tip}, T_camera_tip);
}

StereoFrame StereoRenderer::render(const Pose& T_camera_tip,
                                   const Pose& T_camera_tip_shutter_open) {
  validate_pose(T_camera_tip, "T_camera_tip");
  validate_pose(T_camera_tip_shutter_open, "T_camera_tip_shutter_open");
  const double sweep_px = image_motion_px(T_camera_tip_shutter_open, T_camera_tip);
  const int samples = std::clamp(static_cast<int>(std::ceil(sweep_px /
                                                            config_.motion_blur_step_px)) + 1,
                                 1, config_.motion_blur_samples);
  if (samples == 1) return render_poses({T_camera_tip}, T_camera_tip);
  const Eigen::Quaterniond q_open(T_camera_tip_shutter_open.linear());
  const Eigen::Quaterniond q_close(T_camera_tip.linear());
  std::vector<Pose> poses;
  for (int k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) / (samples - 1);  // open .. close, inclusive
    Pose pose = Pose::Identity();
    pose.linear() = q_open.slerp(t, q_close).toRotationMatrix();
    pose.translation() = (1.0 - t) * T_camera_tip_shutter_open.translation() +
                         t * T_camera_tip.translation();
    poses.push_back(pose);
  }
  return render_poses(poses, T_camera_tip);
}

double StereoRenderer::image_motion_px(const Pose& from, const Pose& to) const {
  const View& view = views_[0];
  const cv::Rect canvas(0, 0, view.width, view.height);
  auto pixel = [&](const Vec3& p) {
    return cv::Point2d(view.fx * p.x() / p.z() + view.cx, view.fy * p.y() / p.z() + view.cy);
  };
  double sweep = 0.0;
  for (const Vec3& vertex : instrument_.mesh().vertices) {
    const Vec3 a = from * vertex;
    const Vec3 b = to * vertex;
    if (a.z() < config_.near_clip_m || b.z() < config_.near_clip_m) continue;
    const cv::Point2d pa = pixel(a), pb = pixel(b);
    if (!canvas.contains(pa) && !canvas.contains(pb)) continue;
    sweep = std::max(sweep, cv::norm(pb - pa));
  }
  return sweep;
}

StereoFrame StereoRenderer::render_tissue_only() { return render_poses({}, Pose::Identity()); }

}  // namespace endoscan::sim
