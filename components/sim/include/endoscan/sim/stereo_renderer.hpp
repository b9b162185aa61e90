#pragma once
/// @file stereo_renderer.hpp
/// Renders what the stereo laparoscope sees: the tissue and the probe instrument with its
/// marker, as raw (distorted, noisy) bgr8 images, plus ground truth for the left camera.

#include "endoscan/sim/camera_model.hpp"
#include "endoscan/sim/instrument.hpp"
#include "endoscan/sim/macro_texture.hpp"
#include "endoscan/sim/surface.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace endoscan::sim {

/// Rendering and sensor settings. Defaults: a 0.25 mm tissue mesh (chord error below 5 um on
/// the default surface), the scope's light between the two lenses, a white Lambertian patch
/// facing the scope at 65 mm rendering at grey level 230, wet-tissue highlights, 30% corner
/// vignetting, a slight optical blur, Gaussian sensor noise of 2.5 grey levels, the static
/// background cached.
struct StereoRendererConfig {
  double mesh_spacing_m = 2.5e-4;
  double near_clip_m = 1e-3;             ///< nothing closer to a lens than this is drawn
  double light_reference_distance_m = 0.065;  ///< irradiance falls off as (this / distance)^2
  double white_level = 230.0;            ///< grey level of albedo 1 at the reference distance
  double ambient = 0.06;                 ///< share of the scope's light arriving indirectly
  bool specular = true;                  ///< wet-tissue and metal highlights on/off
  double tissue_specular = 0.6;          ///< scaled by the texture's gloss map
  double tissue_shininess = 128.0;       ///< Blinn-Phong exponent; powers of two are fastest
  double vignetting = 0.3;               ///< brightness lost at the image corners (0..0.9)
  std::array<double, 3> backdrop_bgr{14.0, 12.0, 12.0};  ///< where no surface is (depth 0)
  double optics_blur_sigma_px = 0.5;     ///< lens/sensor point-spread (0 = off)
  double noise_sigma_grey = 2.5;         ///< Gaussian sensor noise (0 = off)
  /// Motion blur, when a shutter-open pose is given: the instrument is drawn at sub-poses
  /// spaced at most motion_blur_step_px apart in the image (a still probe costs one), capped
  /// at motion_blur_samples (4 keeps a fast-moving frame within the 40 ms budget).
  int motion_blur_samples = 4;
  double motion_blur_step_px = 1.5;
  bool cache_background = true;          ///< false re-renders the tissue every frame (benchmark)
  std::uint32_t seed = 5;                ///< sensor noise
};

/// Where the centre of one marker dot appears (exact projection, lens distortion applied, no
/// noise) and whether it is seen: in front of the lens, inside the image, the printed face
/// turned toward the camera, and no instrument part or tissue on the line of sight.
struct MarkerDotTruth {
  Eigen::Vector2d pixel{0.0, 0.0};
  bool visible = false;
};

/// One stereo pair. Images are the raw camera images (distorted, as a ROS camera driver's
/// image_raw); depth and dot truth refer to the pose the frame was rendered at.
struct StereoFrame {
  cv::Mat left_bgr;      ///< CV_8UC3, bgr8
  cv::Mat right_bgr;     ///< CV_8UC3, bgr8
  cv::Mat left_depth_m;  ///< CV_32F, z in the left camera frame (metres), 0 where nothing
  std::vector<MarkerDotTruth> left_dots;   ///< in the marker file's dot order
  std::vector<MarkerDotTruth> right_dots;
};

/// A software rasteriser for the simulated stereo laparoscope, on one core. Each view is first
/// rendered as an ideal pinhole image on a canvas padded to cover the lens's field, with a
/// z-buffer: the tissue mesh (perspective-correct interpolation of tissue (x, y) into the
/// MacroTexture, Lambertian + Blinn-Phong from the scope's light with inverse-square falloff)
/// and the instrument (shaft, probe, adapter, anti-aliased marker dots), so occlusion is
/// right both ways. Camera and tissue are static, so the tissue layer (colour and depth) is
/// rendered once per view and each frame only copies it and z-tests the instrument into it.
/// Then, per frame: optional motion blur (the instrument at sub-poses over the exposure, only
/// within the region it sweeps), optical blur, lens distortion by cv::remap with precomputed
/// maps, sensor noise. No shadows: the light sits between the lenses, so the shadows a camera
/// could see are slivers. Deterministic: the same calls in the same order give the same
/// images. Not thread-safe. About 15 ms a pair on one core (tools/bench/bench_stereo_render).
class StereoRenderer {
 public:
  /// Copies everything it is given. Throws std::invalid_argument naming the field on a bad
  /// config, a right camera not parallel to the left one, or a texture smaller than the tissue
  /// patch. Construction renders the tissue layers and lens maps (about 0.3 s).
  StereoRenderer(const StereoRendererConfig& config, const StereoCamera& camera,
                 const Surface& surface, const MacroTexture& texture,
                 const Instrument& instrument);

  /// The pair with the probe tip at T_camera_tip (T_C^D). Throws std::invalid_argument on a
  /// pose that is not finite or not a rigid transform.
  StereoFrame render(const Pose& T_camera_tip);
  /// Same, motion-blurred: the shutter opens with the tip at T_camera_tip_shutter_open and
  /// closes at T_camera_tip (the pose the truth refers to).
  StereoFrame render(const Pose& T_camera_tip, const Pose& T_camera_tip_shutter_open);
  /// The tissue alone (no instrument in view); the dot lists are empty.
  StereoFrame render_tissue_only();

  const StereoCamera& camera() const { return camera_; }
  const Instrument& instrument() const { return instrument_; }
  const StereoRendererConfig& config() const { return config_; }

  /// One camera's ideal pinhole canvas and its per-view caches (internal; public so the
  /// implementation's free functions can take it).
  struct View {
    CameraModel camera;
    Vec3 origin_left = Vec3::Zero();  ///< optical centre in the left camera frame
    Vec3 light = Vec3::Zero();        ///< the scope's light in this view's frame
    double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  ///< canvas intrinsics (padded cx, cy)
    int width = 0, height = 0;                      ///< canvas size
    cv::Mat map_linear1, map_linear2, map_nearest;  ///< raw pixel -> canvas position
    cv::Mat gain;                                   ///< vignetting, CV_32F over the canvas
    cv::Mat background_bgr, background_depth;       ///< the cached tissue layer
    cv::Mat canvas_bgr, canvas_depth;               ///< per-frame work buffers
    cv::Mat accumulator;                            ///< motion blur sum, CV_32FC3
  };

 private:
  View make_view(const CameraModel& camera, const Vec3& origin_left) const;
  void build_tissue_mesh();
  void render_background(View& view) const;
  void draw_instrument(View& view, const Pose& T_camera_tip);
  void compose(View& view, const std::vector<Pose>& tip_poses);
  /// The largest image displacement (left canvas, px) of an instrument vertex between poses.
  double image_motion_px(const Pose& from, const Pose& to) const;
  /// Canvas pixels the instrument may cover at this pose (empty if none).
  cv::Rect instrument_rect(const View& view, const Pose& T_camera_tip) const;
  cv::Mat finish_image(const View& view);
  cv::Mat left_depth() const;
  std::vector<MarkerDotTruth> dot_truth(const View& view, const Pose& T_camera_tip) const;
  StereoFrame render_poses(const std::vector<Pose>& tip_poses, const Pose& T_camera_tip);

  StereoRendererConfig config_;
  StereoCamera camera_;
  Surface surface_;
  MacroTexture texture_;
  Instrument instrument_;
  std::vector<Vec3> tissue_vertices_;  ///< left camera frame
  std::vector<Vec3> tissue_normals_;   ///< left camera frame
  std::vector<Eigen::Vector2d> tissue_xy_;
  Vec3 tissue_axis_x_ = Vec3::UnitX();  ///< x_T and y_T in the left camera frame
  Vec3 tissue_axis_y_ = Vec3::UnitY();
  int tissue_nx_ = 0;
  int tissue_ny_ = 0;
  std::array<View, 2> views_;
  std::vector<Vec3> instrument_vertices_;  ///< scratch: instrument in the current view
  std::vector<Vec3> instrument_normals_;
  std::vector<std::int8_t> noise_table_;
  std::mt19937 random_;
};

}  // namespace endoscan::sim
