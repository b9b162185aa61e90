#include "endoscan/marker/dot_detector.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace endoscan::marker {
namespace {

constexpr double kPlatePercentile = 0.75;  // of the surround: plate, even beside the plate edge
constexpr double kMinBoxFill = 0.35;       // binary area / bounding box (a thin ellipse ~0.5)
constexpr int kMaxBoxAspect = 6;

std::string type_name(int type) {
  return "depth " + std::to_string(CV_MAT_DEPTH(type)) + " with " +
         std::to_string(CV_MAT_CN(type)) + " channel(s)";
}

int odd_at_least(int value, int minimum) {
  const int v = std::max(value, minimum);
  return v % 2 == 1 ? v : v + 1;
}

/// Second central moments (normalised by the mass) of a weighted blob.
struct Spread {
  double xx = 0.0, yy = 0.0, xy = 0.0;
  double major() const { return 0.5 * (xx + yy) + std::hypot(0.5 * (xx - yy), xy); }
  double minor() const { return std::max(0.0, 0.5 * (xx + yy) - std::hypot(0.5 * (xx - yy), xy)); }
  double det() const { return xx * yy - xy * xy; }
};

/// Area of a binary blob over the area of the ellipse with its second moments: 1 for a filled
/// ellipse at any orientation and eccentricity, far from 1 for rings, crescents and streaks.
double binary_ellipse_fill(const cv::Mat& blob_mask) {
  const cv::Moments m = cv::moments(blob_mask, true);
  if (m.m00 <= 0.0) return 0.0;
  const Spread s{m.mu20 / m.m00, m.mu02 / m.m00, m.mu11 / m.m00};
  return m.m00 / (4.0 * CV_PI * std::sqrt(std::max(s.det(), 1e-12)));
}

bool touches_border(const cv::Rect& box, const cv::Size& size) {
  return box.x <= 0 || box.y <= 0 || box.x + box.width >= size.width ||
         box.y + box.height >= size.height;
}

/// Darkness-weighted moments over `support` (CV_8U mask) of `window`.
struct DarknessMoments {
  double mass = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;

  void add(double w, double x, double y) {
    mass += w;
    sx += w * x;
    sy += w * y;
    sxx += w * x * x;
    syy += w * y * y;
    sxy += w * x * y;
  }
  cv::Point2d centre() const { return {sx / mass, sy / mass}; }
  Spread spread() const {
    const cv::Point2d c = centre();
    return {sxx / mass - c.x * c.x, syy / mass - c.y * c.y, sxy / mass - c.x * c.y};
  }
};

DarknessMoments darkness_moments(const cv::Mat& window, const cv::Mat& support, double plate) {
  DarknessMoments m;
  for (int y = 0; y < window.rows; ++y) {
    const uchar* grey = window.ptr<uchar>(y);
    const uchar* inside = support.ptr<uchar>(y);
    for (int x = 0; x < window.cols; ++x) {
      const double w = plate - grey[x];
      if (inside[x] != 0 && w > 0.0) m.add(w, x, y);
    }
  }
  return m;
}

}  // namespace

DotDetector::DotDetector(const DotDetectorOptions& options) : options_(options) {}

core::Status DotDetector::to_grey(const cv::Mat& image, const cv::Size& expected_size,
                                  cv::Mat* grey) {
  if (image.empty()) return core::Status::error("image is empty: expected a bgr8 or mono8 image");
  if (!expected_size.empty() && image.size() != expected_size) {
    return core::Status::error("image is " + std::to_string(image.cols) + "x" +
                               std::to_string(image.rows) + ", expected " +
                               std::to_string(expected_size.width) + "x" +
                               std::to_string(expected_size.height) +
                               " (the calibration's size): check the camera and calibration");
  }
  if (image.type() == CV_8UC1) {
    *grey = image;
  } else if (image.type() == CV_8UC3) {
    cv::cvtColor(image, *grey, cv::COLOR_BGR2GRAY);
  } else {
    return core::Status::error("image has " + type_name(image.type()) +
                               ", expected bgr8 (CV_8UC3) or mono8 (CV_8UC1)");
  }
  return core::Status::ok();
}

core::Status DotDetector::detect(const cv::Mat& image, std::vector<DotBlob>* blobs) {
  return detect(image, cv::Rect(0, 0, image.cols, image.rows), blobs);
}

core::Status DotDetector::detect(const cv::Mat& image, const cv::Rect& roi,
                                 std::vector<DotBlob>* blobs) {
  blobs->clear();
  cv::Mat grey;
  if (core::Status status = to_grey(image, {}, &grey); !status) return status;
  const cv::Rect clipped = roi & cv::Rect(0, 0, grey.cols, grey.rows);
  if (clipped.width < 3 || clipped.height < 3) {
    return core::Status::error("region of interest misses the image or is under 3x3 px");
  }
  detect_grey(grey, clipped, options_.block_size_px, blobs);
  return core::Status::ok();
}

void DotDetector::detect_grey(const cv::Mat& grey, const cv::Rect& roi, int block_size_px,
                              std::vector<DotBlob>* blobs) {
  const cv::Mat sub = grey(roi);
  cv::adaptiveThreshold(sub, mask_, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV,
                        odd_at_least(block_size_px, 3), options_.threshold_offset_grey);
  const int count = cv::connectedComponents(mask_, labels_, 8, CV_32S);
  component_stats(count);
  for (int label = 1; label < count; ++label) {
    const cv::Rect box = boxes_[label];
    const int area = areas_[label];
    if (area < options_.min_area_px || area > options_.max_area_px) continue;
    if (area < kMinBoxFill * box.area() || touches_border(box, sub.size())) continue;
    if (std::max(box.width, box.height) > kMaxBoxAspect * std::min(box.width, box.height)) continue;
    DotBlob blob;
    if (!measure(sub, roi, label, box, &blob)) continue;
    blob.area_px = area;
    blobs->push_back(blob);
  }
  std::sort(blobs->begin(), blobs->end(),
            [](const DotBlob& a, const DotBlob& b) { return a.contrast_grey > b.contrast_grey; });
  if (static_cast<int>(blobs->size()) > options_.max_blobs) blobs->resize(options_.max_blobs);
}

// connectedComponentsWithStats costs three times the labelling itself on a mostly empty
// mask; one pass over the foreground gives the areas and boxes needed.
void DotDetector::component_stats(int count) {
  areas_.assign(count, 0);
  boxes_.assign(count, cv::Rect());
  std::vector<cv::Point> low(count, cv::Point(labels_.cols, labels_.rows)), high(count);
  for (int y = 0; y < labels_.rows; ++y) {
    const uchar* m = mask_.ptr<uchar>(y);
    const int* l = labels_.ptr<int>(y);
    for (int x = 0; x < labels_.cols; ++x) {
      if (m[x] == 0) continue;
      const int k = l[x];
      ++areas_[k];
      low[k] = {std::min(low[k].x, x), std::min(low[k].y, y)};
      high[k] = {std::max(high[k].x, x), std::max(high[k].y, y)};
    }
  }
  for (int k = 1; k < count; ++k) {
    boxes_[k] = cv::Rect(low[k], high[k] + cv::Point(1, 1));
  }
}

double DotDetector::plate_level(const cv::Mat& window, const cv::Mat& labels, int label) const {
  std::array<int, 256> histogram{};
  int total = 0;
  for (int y = 0; y < window.rows; ++y) {
    const uchar* grey = window.ptr<uchar>(y);
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < window.cols; ++x) {
      if (l[x] == label) continue;
      ++histogram[grey[x]];
      ++total;
    }
  }
  const int wanted = static_cast<int>(kPlatePercentile * total);
  int seen = 0;
  for (int level = 0; level < 256; ++level) {
    seen += histogram[level];
    if (seen > wanted) return level;
  }
  return 255.0;
}

bool DotDetector::measure(const cv::Mat& grey, const cv::Rect& roi, int label,
                          const cv::Rect& box, DotBlob* blob) const {
  // A window with a ring about a radius wide around the blob: enough plate for its level.
  const int ring = std::max(4, (std::max(box.width, box.height) + 1) / 2);
  const cv::Rect window_rect =
      cv::Rect(box.x - ring, box.y - ring, box.width + 2 * ring, box.height + 2 * ring) &
      cv::Rect(0, 0, grey.cols, grey.rows);
  const cv::Mat window = grey(window_rect);
  const cv::Mat labels = labels_(window_rect);
  cv::Point darkest;
  if (!dark_on_plate(window, labels, label, &darkest, blob)) return false;
  const cv::Mat blob_mask =
      mid_level_mask(window, labels, label, darkest, blob->plate_grey - 0.5 * blob->contrast_grey);
  blob->ellipse_fill = binary_ellipse_fill(blob_mask);
  if (blob->ellipse_fill < options_.min_ellipse_fill ||
      blob->ellipse_fill > options_.max_ellipse_fill) {
    return false;
  }
  // The support: the blob grown by the margin, minus pixels of other blobs (a neighbouring dot).
  cv::Mat support;
  const int grow = 2 * options_.support_margin_px + 1;
  cv::dilate(blob_mask, support, cv::getStructuringElement(cv::MORPH_ELLIPSE, {grow, grow}));
  support.setTo(0, (labels != label) & (labels != 0));
  const DarknessMoments m = darkness_moments(window, support, blob->plate_grey);
  if (m.mass <= 0.0) return false;
  const Spread spread = m.spread();
  blob->inertia_ratio = spread.minor() / std::max(spread.major(), 1e-12);
  if (blob->inertia_ratio < options_.min_inertia_ratio) return false;
  const cv::Point2d centre = m.centre();
  blob->centre_px = {centre.x + window_rect.x + roi.x, centre.y + window_rect.y + roi.y};
  blob->ink_area_px = m.mass / blob->plate_grey;
  blob->major_diameter_px = 4.0 * std::sqrt(spread.major());
  blob->minor_diameter_px = 4.0 * std::sqrt(spread.minor());
  return true;
}

bool DotDetector::dark_on_plate(const cv::Mat& window, const cv::Mat& labels, int label,
                                cv::Point* darkest_at, DotBlob* blob) const {
  const double plate = plate_level(window, labels, label);
  const cv::Mat blob_mask = labels == label;
  double darkest = 0.0;
  cv::minMaxLoc(window, &darkest, nullptr, darkest_at, nullptr, blob_mask);
  blob->plate_grey = plate;
  blob->contrast_grey = plate - darkest;
  blob->mean_contrast_grey = plate - cv::mean(window, blob_mask)[0];
  return plate >= options_.min_plate_grey && blob->contrast_grey >= options_.min_contrast_grey &&
         blob->contrast_grey >= options_.min_contrast_ratio * plate;
}

/// The dot as the pixels darker than halfway between plate and ink, connected to its darkest
/// pixel: its true outline whatever its size and blur (the local-mean threshold that found it
/// shrinks large dots and swells blurred ones), not entering other blobs.
cv::Mat DotDetector::mid_level_mask(const cv::Mat& window, const cv::Mat& labels, int label,
                                    const cv::Point& darkest, double level) {
  cv::Mat mask = (window < level) & ((labels == label) | (labels == 0));
  cv::floodFill(mask, darkest, cv::Scalar(128), nullptr, cv::Scalar(0), cv::Scalar(0), 8);
  return mask == 128;
}

bool DotDetector::find_near(const cv::Mat& grey, const cv::Point2d& predicted_px,
                            double diameter_px, double max_shift_px, DotBlob* blob) {
  const int half = static_cast<int>(std::ceil(1.2 * diameter_px + max_shift_px + 3.0));
  const cv::Rect roi = cv::Rect(static_cast<int>(std::lround(predicted_px.x)) - half,
                                static_cast<int>(std::lround(predicted_px.y)) - half,
                                2 * half + 1, 2 * half + 1) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (roi.width < 3 || roi.height < 3) return false;
  // A window three dots wide keeps a close (large) dot from dragging the local mean down.
  const int block = odd_at_least(static_cast<int>(3.0 * diameter_px), options_.block_size_px);
  std::vector<DotBlob> found;
  detect_grey(grey, roi, block, &found);
  double best = max_shift_px;
  bool any = false;
  for (const DotBlob& candidate : found) {
    const double shift = std::hypot(candidate.centre_px.x - predicted_px.x,
                                    candidate.centre_px.y - predicted_px.y);
    const double size_ratio = candidate.major_diameter_px / std::max(diameter_px, 1e-6);
    if (shift <= best && size_ratio > 0.5 && size_ratio < 2.0) {
      best = shift;
      *blob = candidate;
      any = true;
    }
  }
  return any;
}

}  // namespace endoscan::marker
