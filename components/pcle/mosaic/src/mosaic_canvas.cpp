#include "endoscan/pcle/mosaic_canvas.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace endoscan::pcle {

MosaicCanvas::MosaicCanvas(const MosaicCanvasOptions& options) : options_(options) {
  options_.frame_width_px = std::max(1, options_.frame_width_px);
  options_.frame_height_px = std::max(1, options_.frame_height_px);
  build_mask();
  clear();
}

void MosaicCanvas::build_mask() {
  const int w = options_.frame_width_px;
  const int h = options_.frame_height_px;
  const double radius = options_.disc_radius_fraction * w;
  const double feather = std::max(1.0, options_.feather_fraction * radius);
  mask_.create(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    auto* row = mask_.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const double r = std::hypot(x - (w - 1) / 2.0, y - (h - 1) / 2.0);
      row[x] = static_cast<float>(std::clamp((radius - r) / feather, 0.0, 1.0));
    }
  }
  // Row 0 and column 0 have no neighbour above or left to interpolate from: they weigh
  // nothing (a disc that fills the frame loses one pixel at its rim).
  mask_.row(0).setTo(0.0F);
  mask_.col(0).setTo(0.0F);
  spans_.assign(static_cast<std::size_t>(h), {0, 0});
  for (int y = 1; y < h; ++y) {
    const auto* row = mask_.ptr<float>(y);
    int x0 = 1;
    int x1 = w;
    while (x0 < w && row[x0] <= 0.0F) {
      ++x0;
    }
    while (x1 > x0 && row[x1 - 1] <= 0.0F) {
      --x1;
    }
    spans_[static_cast<std::size_t>(y)] = {x0, x1};
  }
}

void MosaicCanvas::clear() {
  sum_.release();
  weight_.release();
  origin_px_ = cv::Point2d();
  frames_ = 0;
  preview_.release();
  preview_factor_ = 0;
  dirty_ = cv::Rect();
}

bool MosaicCanvas::add(const cv::Mat& frame, cv::Point2d position_px) {
  if (frame.type() != CV_32FC1 || frame.size() != mask_.size()) {
    return false;
  }
  if (sum_.empty()) {
    sum_ = cv::Mat::zeros(mask_.size(), CV_32F);
    weight_ = cv::Mat::zeros(mask_.size(), CV_32F);
    origin_px_ = cv::Point2d((mask_.cols - 1) / 2.0, (mask_.rows - 1) / 2.0);
  }
  // Frame box in canvas pixels; growing moves the origin by whole pixels, so recompute.
  const auto box_left = [&] { return origin_px_.x + position_px.x - (mask_.cols - 1) / 2.0; };
  const auto box_top = [&] { return origin_px_.y + position_px.y - (mask_.rows - 1) / 2.0; };
  ensure_contains(cv::Rect(static_cast<int>(std::floor(box_left())),
                           static_cast<int>(std::floor(box_top())), mask_.cols, mask_.rows));
  const double left = box_left();
  const double top = box_top();
  const cv::Point whole(static_cast<int>(std::floor(left)), static_cast<int>(std::floor(top)));
  blend(frame, whole, static_cast<float>(left - whole.x), static_cast<float>(top - whole.y));
  dirty_ |= cv::Rect(whole, cv::Size(mask_.cols + 1, mask_.rows + 1));  // + the bilinear column and row
  ++frames_;
  return true;
}

void MosaicCanvas::blend(const cv::Mat& frame, cv::Point whole, float fx, float fy) {
  // Canvas pixel (x, y) of the frame's box shows the frame at (x - fx, y - fy): a bilinear
  // blend of four pixels, fused with the weighting and only over the disc's span of each
  // row (a quarter of the square is outside it). One pass instead of warp + two adds.
  const float w11 = (1.0F - fx) * (1.0F - fy);
  const float w01 = fx * (1.0F - fy);
  const float w10 = (1.0F - fx) * fy;
  const float w00 = fx * fy;
  for (int y = 0; y < mask_.rows; ++y) {
    const auto [x0, x1] = spans_[static_cast<std::size_t>(y)];
    const float* row = frame.ptr<float>(y);
    if (x0 >= x1) {
      continue;
    }
    const float* above = frame.ptr<float>(y - 1);  // spans_ keep row 0 and column 0 out
    const float* m = mask_.ptr<float>(y);
    float* sum = sum_.ptr<float>(whole.y + y) + whole.x;
    float* weight = weight_.ptr<float>(whole.y + y) + whole.x;
    for (int x = x0; x < x1; ++x) {
      const float v = w11 * row[x] + w01 * row[x - 1] + w10 * above[x] + w00 * above[x - 1];
      sum[x] += m[x] * v;
      weight[x] += m[x];
    }
  }
}

void MosaicCanvas::ensure_contains(const cv::Rect& roi) {
  const cv::Rect canvas(0, 0, sum_.cols, sum_.rows);
  if ((roi & canvas) == roi) {
    return;
  }
  // Growing copies the whole canvas: by half its size at least, so the copies cost O(1)
  // per frame however far the probe travels.
  const int mx = std::max(std::max(0, options_.growth_margin_px), sum_.cols / 2);
  const int my = std::max(std::max(0, options_.growth_margin_px), sum_.rows / 2);
  const int grow_left = roi.x < 0 ? -roi.x + mx : 0;
  const int grow_top = roi.y < 0 ? -roi.y + my : 0;
  const int grow_right = roi.br().x > canvas.br().x ? roi.br().x - canvas.br().x + mx : 0;
  const int grow_bottom = roi.br().y > canvas.br().y ? roi.br().y - canvas.br().y + my : 0;
  cv::Mat sum;
  cv::Mat weight;
  cv::copyMakeBorder(sum_, sum, grow_top, grow_bottom, grow_left, grow_right,
                     cv::BORDER_CONSTANT, 0);
  cv::copyMakeBorder(weight_, weight, grow_top, grow_bottom, grow_left, grow_right,
                     cv::BORDER_CONSTANT, 0);
  sum_ = sum;
  weight_ = weight;
  origin_px_ += cv::Point2d(grow_left, grow_top);
  preview_factor_ = 0;  // every block moved
}

cv::Mat MosaicCanvas::image() const {
  if (sum_.empty()) {
    return cv::Mat::zeros(weight_.size(), CV_8UC1);
  }
  return mean_image(cv::Rect(0, 0, sum_.cols, sum_.rows));
}

cv::Mat MosaicCanvas::mean_image(const cv::Rect& canvas_rect) const {
  const cv::Mat weight = weight_(canvas_rect);
  cv::Mat mean;
  cv::divide(sum_(canvas_rect), cv::max(weight, 1e-6), mean);
  cv::Mat out;
  mean.convertTo(out, CV_8U);
  out.setTo(0, weight <= 1e-3);
  return out;
}

const cv::Mat& MosaicCanvas::preview(int max_px, int* factor) {
  const int longest = std::max(weight_.cols, weight_.rows);
  const int f = std::max(1, (longest + max_px - 1) / std::max(1, max_px));
  *factor = f;
  if (sum_.empty()) {
    preview_.release();
    return preview_;
  }
  const cv::Rect blocks(0, 0, weight_.cols / f * f, weight_.rows / f * f);
  if (f != preview_factor_) {
    preview_.create(blocks.height / f, blocks.width / f, CV_8UC1);
    render_preview(blocks, f);
  } else if (!dirty_.empty()) {
    // Out to whole blocks, so each block is averaged over all of its pixels as before.
    const cv::Point tl(dirty_.x / f * f, dirty_.y / f * f);
    const cv::Point br((dirty_.br().x + f - 1) / f * f, (dirty_.br().y + f - 1) / f * f);
    const cv::Rect touched = cv::Rect(tl, br) & blocks;
    if (!touched.empty()) render_preview(touched, f);
  }
  preview_factor_ = f;
  dirty_ = cv::Rect();
  return preview_;
}

void MosaicCanvas::render_preview(const cv::Rect& canvas_rect, int factor) {
  const cv::Mat full = mean_image(canvas_rect);
  const cv::Rect target(canvas_rect.x / factor, canvas_rect.y / factor, canvas_rect.width / factor,
                        canvas_rect.height / factor);
  if (factor == 1) {
    full.copyTo(preview_(target));
    return;
  }
  cv::Mat reduced;
  cv::resize(full, reduced, target.size(), 0.0, 0.0, cv::INTER_AREA);
  reduced.copyTo(preview_(target));
}

cv::Mat MosaicCanvas::coverage() const {
  if (weight_.empty()) {
    return {};
  }
  return weight_ > 1e-3;
}

}  // namespace endoscan::pcle
