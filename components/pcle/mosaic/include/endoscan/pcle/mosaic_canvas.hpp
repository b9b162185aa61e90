#pragma once
/// @file mosaic_canvas.hpp
/// The growing, feathered mosaic image.

#include <opencv2/core.hpp>

#include <utility>
#include <vector>

namespace endoscan::pcle {

/// Canvas geometry and feathering. Defaults: a 300 px frame whose disc (the bundle's image
/// circle) fills it.
struct MosaicCanvasOptions {
  int frame_width_px = 300;
  int frame_height_px = 300;
  double fov_um = 240.0;               ///< field of view across frame_width_px
  double disc_radius_fraction = 0.47;  ///< weights vanish at this fraction of the width
  /// Weights rise linearly from 0 at the disc radius to 1 this far inside; the default
  /// (the whole radius) makes a cone, which hides seams best.
  double feather_fraction = 1.0;
  int growth_margin_px = 256;          ///< extra room added on a side that overflows
};

/// The mosaic as a weighted sum and a sum of weights (CV_32F). Each frame is added with a
/// per-pixel weight that falls to zero toward the disc edge, so a new frame blends into,
/// and never abruptly overwrites, what earlier frames showed. Frames are placed at
/// sub-pixel positions (bilinear shift of the frame) relative to the first frame's centre
/// (x right, y down); the canvas grows with a margin whenever a frame would fall outside,
/// and origin_px() keeps track of where the first frame's centre lies in it.
class MosaicCanvas {
 public:
  explicit MosaicCanvas(const MosaicCanvasOptions& options = {});

  /// frame: CV_32FC1 (DN) of the configured size; position of its centre in mosaic pixels.
  /// Returns false (canvas unchanged) on a wrong type or size.
  bool add(const cv::Mat& frame, cv::Point2d position_px);
  void clear();

  cv::Mat image() const;           ///< CV_8UC1, 0 where nothing was seen
  /// image() reduced by the smallest integer factor that makes neither side exceed max_px
  /// (INTER_AREA over factor x factor blocks; a partial block at the right or bottom edge is
  /// dropped), kept between calls: only the blocks that frames touched since the last call
  /// are recomputed, the whole only when the canvas grew or the factor changed. image() of a
  /// 2 mm scan is 10-20 Mpx, about a second per call on a busy core; at the mosaic's 5 Hz that
  /// starved the frames' registration. Sets *factor; empty before the first frame.
  const cv::Mat& preview(int max_px, int* factor);
  cv::Mat coverage() const;        ///< CV_8UC1, 255 where some frame contributed
  cv::Point2d origin_px() const { return origin_px_; }  ///< first frame's centre in image()
  cv::Size size() const { return weight_.size(); }
  double um_per_px() const { return options_.fov_um / options_.frame_width_px; }
  int frame_count() const { return frames_; }
  const cv::Mat& weight_mask() const { return mask_; }  ///< per-frame weights, CV_32F

 private:
  void build_mask();
  void ensure_contains(const cv::Rect& roi);  ///< roi in canvas pixels
  void blend(const cv::Mat& frame, cv::Point whole, float fx, float fy);
  cv::Mat mean_image(const cv::Rect& canvas_rect) const;          ///< image() of a part
  void render_preview(const cv::Rect& canvas_rect, int factor);  ///< rect: whole blocks

  MosaicCanvasOptions options_;
  cv::Mat mask_;
  cv::Mat sum_;
  cv::Mat weight_;
  std::vector<std::pair<int, int>> spans_;  ///< per mask row: [first, last) non-zero column
  cv::Point2d origin_px_;
  int frames_ = 0;
  cv::Mat preview_;
  int preview_factor_ = 0;  ///< 0: preview_ must be rendered whole
  cv::Rect dirty_;          ///< canvas pixels blended since the last preview()
};

}  // namespace endoscan::pcle
