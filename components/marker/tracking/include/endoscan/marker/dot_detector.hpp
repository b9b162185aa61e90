#pragma once
/// @file dot_detector.hpp
/// Step 1 of the marker tracker: dark round blobs (the marker's printed dots) on the bright
/// plate, with sub-pixel centres.

#include "endoscan/core/status.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace endoscan::marker {

/// Detection thresholds. Defaults suit the 10 x 8 mm KeyDot plate at 35-120 mm from a
/// 720x576 laparoscope (dots 7-40 px across): a 51 px local-mean window (wider than the largest
/// dot, so a dot pulls the mean down by at most about half its contrast), a pixel counts as
/// dark 12 grey levels below that mean, and a blob must be at least 40 grey levels and 70% of
/// the plate's brightness darker than the plate around it (printed ink is ~95%, also when
/// blurred or smeared by up to its own size; dark spots in tissue texture stay well below),
/// and seen no more than 70 degrees from face-on.
struct DotDetectorOptions {
  int block_size_px = 51;                ///< local-mean window (odd, >= 3)
  double threshold_offset_grey = 12.0;   ///< dark = this far below the local mean
  int min_area_px = 10;                  ///< binary blob area bounds
  int max_area_px = 3000;
  double min_contrast_grey = 40.0;       ///< plate level - darkest pixel of the blob
  double min_contrast_ratio = 0.7;       ///< contrast / plate level
  double min_plate_grey = 60.0;          ///< the surround must be this bright
  double min_inertia_ratio = 0.12;       ///< minor / major second moment: cos^2(tilt), 70 deg
  double min_ellipse_fill = 0.75;        ///< binary area / area of its moment ellipse
  double max_ellipse_fill = 1.25;
  int support_margin_px = 2;             ///< edge pixels beyond the binary blob that count
  int max_blobs = 64;                    ///< keep the most contrasted
};

/// One dark blob. The centre is the intensity-weighted centroid of the darkness
/// (plate level - grey) over the blob and a thin margin around it, so anti-aliased and
/// blurred edges pull it exactly as much on every side; ink_area_px (the darkness integral
/// over the plate level) does not change under blur and serves as the dot's size.
struct DotBlob {
  cv::Point2d centre_px{0.0, 0.0};
  double ink_area_px = 0.0;
  int area_px = 0;                 ///< area of the local-mean threshold's blob
  double major_diameter_px = 0.0;  ///< 4 sqrt(largest eigenvalue of the darkness covariance)
  double minor_diameter_px = 0.0;
  double inertia_ratio = 0.0;      ///< minor / major eigenvalue, 1 for a circle
  double ellipse_fill = 0.0;       ///< 1 for a filled ellipse (of the mid-level outline)
  double contrast_grey = 0.0;      ///< plate level - darkest pixel
  double mean_contrast_grey = 0.0; ///< plate level - mean grey over the binary blob
  double plate_grey = 0.0;         ///< brightness of the plate around the blob
};

/// Finds the marker's dots in a grey image: a local adaptive threshold (the plate, not the
/// whole image, sets what "dark" means, so the dark backdrop, bright tissue and specular
/// highlights beside a dot do not move the threshold much), connected components, then per
/// blob the plate level from the brighter pixels around it, a contrast test against it (which
/// rejects tissue texture and the dark backdrop), shape tests on the binary blob, and a
/// darkness-weighted centroid. Full-frame or within a region of interest; find_near() looks for
/// one dot around a predicted position (tracking, stereo). Keeps work buffers: not
/// thread-safe, one per thread.
class DotDetector {
 public:
  explicit DotDetector(const DotDetectorOptions& options = {});

  /// bgr8 (CV_8UC3) or mono8 (CV_8UC1) -> mono8 (no copy for mono8). `expected_size` empty
  /// accepts any size. Errors name the type or size received and the one expected.
  static core::Status to_grey(const cv::Mat& image, const cv::Size& expected_size, cv::Mat* grey);

  /// All blobs in the image (bgr8 or mono8), most contrasted first.
  core::Status detect(const cv::Mat& image, std::vector<DotBlob>* blobs);
  /// Blobs entirely inside `roi` (clipped to the image), in full-image coordinates.
  core::Status detect(const cv::Mat& image, const cv::Rect& roi, std::vector<DotBlob>* blobs);
  /// The blob nearest `predicted_px` within `max_shift_px`, searched in a window sized for a
  /// dot of about `diameter_px`; false if there is none or its size is off by more than 2x.
  bool find_near(const cv::Mat& grey, const cv::Point2d& predicted_px, double diameter_px,
                 double max_shift_px, DotBlob* blob);

  const DotDetectorOptions& options() const { return options_; }

 private:
  void detect_grey(const cv::Mat& grey, const cv::Rect& roi, int block_size_px,
                   std::vector<DotBlob>* blobs);
  bool measure(const cv::Mat& grey, const cv::Rect& roi, int label, const cv::Rect& box,
               DotBlob* blob) const;
  bool dark_on_plate(const cv::Mat& window, const cv::Mat& labels, int label,
                     cv::Point* darkest_at, DotBlob* blob) const;
  static cv::Mat mid_level_mask(const cv::Mat& window, const cv::Mat& labels, int label,
                                const cv::Point& darkest, double level);
  double plate_level(const cv::Mat& window, const cv::Mat& labels, int label) const;

  DotDetectorOptions options_;
  void component_stats(int count);

  cv::Mat mask_, labels_;  // work buffers
  std::vector<int> areas_;
  std::vector<cv::Rect> boxes_;
};

}  // namespace endoscan::marker
