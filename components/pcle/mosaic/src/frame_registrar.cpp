#include "endoscan/pcle/frame_registrar.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace endoscan::pcle {
namespace {

/// Vertex of the parabola through (-1, l), (0, c), (1, r); 0 when not a maximum.
double parabola_peak(double l, double c, double r) {
  const double denom = l - 2.0 * c + r;
  if (denom >= 0.0) {
    return 0.0;
  }
  return std::clamp(0.5 * (l - r) / denom, -0.5, 0.5);
}

cv::Rect bounds_of(const cv::Mat& m) { return {0, 0, m.cols, m.rows}; }

}  // namespace

FrameRegistrar::FrameRegistrar(const FrameRegistrarOptions& options) : options_(options) {
  options_.template_px = std::max(16, options_.template_px & ~3);  // halves stay even
  options_.fine_search_px = std::max(1, options_.fine_search_px);
}

void FrameRegistrar::prepare(const cv::Mat& core_removed, PreparedFrame& out) const {
  if (options_.normalise_sigma_px <= 0.0) {
    core_removed.copyTo(out.full);
  } else {
    // The low-pass is smooth: an eighth-resolution blur (+-2.5 sigma), bilinearly enlarged,
    // costs a fraction of a full-resolution one with a 120-tap kernel.
    constexpr double kScale = 0.125;
    const double sigma = options_.normalise_sigma_px * kScale;
    const int k = 2 * static_cast<int>(std::ceil(2.5 * sigma)) + 1;
    cv::resize(core_removed, small_, cv::Size(), kScale, kScale, cv::INTER_AREA);
    cv::GaussianBlur(small_, small_, cv::Size(k, k), sigma, sigma, cv::BORDER_REPLICATE);
    cv::resize(small_, low_, core_removed.size(), 0, 0, cv::INTER_LINEAR);
    cv::max(low_, 1.0, low_);  // the dark outside of the disc
    cv::divide(core_removed, low_, out.full, 100.0);
  }
  out.half.release();  // built by the coarse search, which few frames need
}

const cv::Mat& FrameRegistrar::half_of(const PreparedFrame& frame, cv::Mat& scratch) {
  if (!frame.half.empty()) {
    return frame.half;
  }
  cv::pyrDown(frame.full, scratch);
  return scratch;
}

bool FrameRegistrar::is_dark(const cv::Mat& raw) const {
  return cv::mean(raw)[0] < options_.min_mean_dn;
}

bool FrameRegistrar::is_textureless(const cv::Mat& core_removed) const {
  const int t = std::min({options_.template_px, core_removed.cols, core_removed.rows});
  const cv::Rect centre((core_removed.cols - t) / 2, (core_removed.rows - t) / 2, t, t);
  cv::Scalar mean;
  cv::Scalar sd;
  cv::meanStdDev(core_removed(centre), mean, sd);
  return sd[0] < options_.min_texture_dn;
}

// The structure tensor J = sum of g g^T over the window: one dominant eigenvalue is an edge,
// whose direction (the eigenvector of the small one) registration cannot measure.
std::optional<cv::Point2d> FrameRegistrar::edge_direction(const PreparedFrame& frame) const {
  if (options_.edge_coherence > 1.0 || frame.full.empty()) return std::nullopt;
  const int w = std::min({options_.edge_window_px, frame.full.cols, frame.full.rows});
  const cv::Rect window((frame.full.cols - w) / 2, (frame.full.rows - w) / 2, w, w);
  cv::Sobel(frame.full(window), gx_, CV_32F, 1, 0);
  cv::Sobel(frame.full(window), gy_, CV_32F, 0, 1);
  const double jxx = gx_.dot(gx_);
  const double jyy = gy_.dot(gy_);
  const double jxy = gx_.dot(gy_);
  const double trace = jxx + jyy;
  const double spread = std::sqrt((jxx - jyy) * (jxx - jyy) + 4.0 * jxy * jxy);
  if (!(trace > 0.0) || spread < options_.edge_coherence * trace) return std::nullopt;
  // The gradient's dominant direction is at angle theta; the edge runs across it.
  const double theta = 0.5 * std::atan2(2.0 * jxy, jxx - jyy);
  return cv::Point2d(-std::sin(theta), std::cos(theta));
}

bool FrameRegistrar::confident(const PairMatch& m) const {
  return m.found && m.ncc >= options_.min_ncc && m.sharpness >= options_.min_sharpness;
}

PairMatch FrameRegistrar::match(const PreparedFrame& current, const PreparedFrame& reference,
                                cv::Point2d predicted_px, int search_px) const {
  const int t = options_.template_px;
  const cv::Mat& cur = current.full;
  if (cur.empty() || cur.size() != reference.full.size() || cur.cols < t || cur.rows < t ||
      std::hypot(predicted_px.x, predicted_px.y) > options_.max_offset_px) {
    return {};
  }
  // The template sits in the middle of the overlap, so it stays inside both discs.
  const double cx = (cur.cols - 1) / 2.0 - predicted_px.x / 2.0;
  const double cy = (cur.rows - 1) / 2.0 - predicted_px.y / 2.0;
  cv::Point tl(static_cast<int>(std::lround(cx - t / 2.0)),
               static_cast<int>(std::lround(cy - t / 2.0)));
  tl.x = std::clamp(tl.x, 0, cur.cols - t) & ~1;
  tl.y = std::clamp(tl.y, 0, cur.rows - t) & ~1;
  const int search = search_px < 0 ? options_.search_px : search_px;
  cv::Point offset(static_cast<int>(std::lround(predicted_px.x)),
                   static_cast<int>(std::lround(predicted_px.y)));
  if (search > options_.fine_search_px) {
    offset = coarse(current, reference, tl, predicted_px, search);
  }
  PairMatch m = fine(cur, reference.full, tl, offset);
  if (m.found && options_.refine_iterations > 0) {
    m.offset_px = refine(cur(cv::Rect(tl, cv::Size(t, t))), reference.full, tl, m.offset_px);
  }
  return m;
}

cv::Point FrameRegistrar::coarse(const PreparedFrame& current, const PreparedFrame& reference,
                                 cv::Point template_tl, cv::Point2d predicted_px,
                                 int search_px) const {
  const int th = options_.template_px / 2;
  const int sh = search_px / 2 + 1;
  const cv::Point tl_h = template_tl / 2;
  const cv::Point expected_h(static_cast<int>(std::lround((template_tl.x + predicted_px.x) / 2)),
                             static_cast<int>(std::lround((template_tl.y + predicted_px.y) / 2)));
  const cv::Rect window =
      cv::Rect(expected_h.x - sh, expected_h.y - sh, th + 2 * sh, th + 2 * sh) &
      bounds_of(half_of(reference, reference_half_));
  const cv::Point fallback(static_cast<int>(std::lround(predicted_px.x)),
                           static_cast<int>(std::lround(predicted_px.y)));
  if (window.width < th + 2 || window.height < th + 2) {
    return fallback;
  }
  cv::Mat score;
  cv::matchTemplate(half_of(reference, reference_half_)(window),
                    half_of(current, current_half_)(cv::Rect(tl_h, cv::Size(th, th))),
                    score, cv::TM_CCOEFF_NORMED);
  cv::Point peak;
  cv::minMaxLoc(score, nullptr, nullptr, nullptr, &peak);
  return (window.tl() + peak) * 2 - template_tl;
}

PairMatch FrameRegistrar::fine(const cv::Mat& current, const cv::Mat& reference,
                               cv::Point template_tl, cv::Point offset_px) const {
  const int t = options_.template_px;
  NccSurface& surface = surface_;
  surface.reset(current(cv::Rect(template_tl, cv::Size(t, t))), reference, template_tl,
                offset_px, options_.fine_max_travel_px + 2);
  // Hill-climb over whole pixels: a smooth NCC surface needs a dozen or two evaluations
  // where an exhaustive search over the same travel would take hundreds.
  cv::Point peak = offset_px;
  double peak_ncc = surface.at(peak);
  for (int step = 0; step < 4 * options_.fine_max_travel_px; ++step) {
    cv::Point best = peak;
    double best_ncc = peak_ncc;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const double v = surface.at(peak + cv::Point(dx, dy));
        if (v > best_ncc) {
          best = peak + cv::Point(dx, dy);
          best_ncc = v;
        }
      }
    }
    if (best == peak) {
      break;
    }
    peak = best;
    peak_ncc = best_ncc;
  }
  PairMatch m;
  const cv::Point travel = peak - offset_px;
  if (!std::isfinite(peak_ncc) || std::max(std::abs(travel.x), std::abs(travel.y)) >
                                      options_.fine_max_travel_px) {
    return m;  // off the reference, or no peak near the start
  }
  const auto at = [&](int dx, int dy) { return surface.at(peak + cv::Point(dx, dy)); };
  const double ring = (at(-2, 0) + at(2, 0) + at(0, -2) + at(0, 2)) / 4.0;
  if (!std::isfinite(ring)) {
    return m;
  }
  m.found = true;
  m.ncc = peak_ncc;
  m.sharpness = peak_ncc - ring;
  m.offset_px = cv::Point2d(peak.x + parabola_peak(at(-1, 0), peak_ncc, at(1, 0)),
                            peak.y + parabola_peak(at(0, -1), peak_ncc, at(0, 1)));
  return m;
}

void NccSurface::reset(const cv::Mat& templ, const cv::Mat& reference, cv::Point template_tl,
                       cv::Point centre, int radius) {
  templ.convertTo(zero_mean_, CV_32F);
  const double mean = cv::mean(zero_mean_)[0];
  zero_mean_ -= mean;
  norm_ = std::sqrt(zero_mean_.dot(zero_mean_));
  reference_ = reference;
  template_tl_ = template_tl;
  centre_ = centre;
  radius_ = radius;
  const int side = 2 * radius + 1;
  values_.assign(static_cast<std::size_t>(side) * side, std::numeric_limits<double>::quiet_NaN());
}

double NccSurface::at(cv::Point offset) {
  const cv::Point rel = offset - centre_ + cv::Point(radius_, radius_);
  const int side = 2 * radius_ + 1;
  if (rel.x < 0 || rel.y < 0 || rel.x >= side || rel.y >= side) {
    return -std::numeric_limits<double>::infinity();
  }
  double& slot = values_[static_cast<std::size_t>(rel.y) * side + rel.x];
  if (std::isnan(slot)) {
    slot = evaluate(template_tl_ + offset);
  }
  return slot;
}

double NccSurface::evaluate(cv::Point window_tl) const {
  const cv::Rect window(window_tl, zero_mean_.size());
  if ((window & cv::Rect(0, 0, reference_.cols, reference_.rows)) != window || norm_ <= 0.0) {
    return -std::numeric_limits<double>::infinity();
  }
  // One pass: the template is zero-mean, so the numerator needs no window mean.
  double tw = 0.0;
  double w = 0.0;
  double ww = 0.0;
  for (int y = 0; y < window.height; ++y) {
    const float* r = reference_.ptr<float>(window.y + y) + window.x;
    const float* t = zero_mean_.ptr<float>(y);
    float row_tw = 0.0F;
    float row_w = 0.0F;
    float row_ww = 0.0F;
    for (int x = 0; x < window.width; ++x) {
      row_tw += t[x] * r[x];
      row_w += r[x];
      row_ww += r[x] * r[x];
    }
    tw += row_tw;
    w += row_w;
    ww += row_ww;
  }
  const double var = ww - w * w / static_cast<double>(zero_mean_.total());
  return var > 0.0 ? tw / (norm_ * std::sqrt(var)) : 0.0;
}

namespace {

/// Sums over the template that the Lucas-Kanade steps reuse.
struct TemplateSums {
  double mean = 0.0;
  double sd = 0.0;
  double gx = 0.0;   ///< sum of the x gradient
  double gy = 0.0;
  double gxt = 0.0;  ///< sum of x gradient times template
  double gyt = 0.0;
};

/// Sums over the reference sampled (bilinearly) under the template at a sub-pixel origin.
struct WarpSums {
  double w = 0.0;
  double ww = 0.0;
  double gxw = 0.0;
  double gyw = 0.0;
};

TemplateSums template_sums(const cv::Mat& templ, const cv::Mat& gx, const cv::Mat& gy) {
  TemplateSums s;
  double tt = 0.0;
  for (int y = 0; y < templ.rows; ++y) {
    const auto* t = templ.ptr<float>(y);
    const auto* ax = gx.ptr<float>(y);
    const auto* ay = gy.ptr<float>(y);
    for (int x = 0; x < templ.cols; ++x) {
      s.mean += t[x];
      tt += static_cast<double>(t[x]) * t[x];
      s.gx += ax[x];
      s.gy += ay[x];
      s.gxt += static_cast<double>(ax[x]) * t[x];
      s.gyt += static_cast<double>(ay[x]) * t[x];
    }
  }
  const double n = static_cast<double>(templ.total());
  s.mean /= n;
  s.sd = std::sqrt(std::max(0.0, tt / n - s.mean * s.mean));
  return s;
}

/// One pass: bilinear sampling fused with the four sums (getRectSubPix + meanStdDev + two
/// dot products cost three times as much). False if the window leaves the reference.
bool warp_sums(const cv::Mat& reference, cv::Point2d origin, const cv::Mat& gx,
               const cv::Mat& gy, WarpSums* out) {
  const int x0 = static_cast<int>(std::floor(origin.x));
  const int y0 = static_cast<int>(std::floor(origin.y));
  if (x0 < 0 || y0 < 0 || x0 + gx.cols + 1 > reference.cols || y0 + gx.rows + 1 > reference.rows) {
    return false;
  }
  const auto fx = static_cast<float>(origin.x - x0);
  const auto fy = static_cast<float>(origin.y - y0);
  const float a00 = (1.0F - fx) * (1.0F - fy);
  const float a01 = fx * (1.0F - fy);
  const float a10 = (1.0F - fx) * fy;
  const float a11 = fx * fy;
  WarpSums s;
  for (int y = 0; y < gx.rows; ++y) {
    const float* r0 = reference.ptr<float>(y0 + y) + x0;
    const float* r1 = reference.ptr<float>(y0 + y + 1) + x0;
    const auto* ax = gx.ptr<float>(y);
    const auto* ay = gy.ptr<float>(y);
    float w = 0.0F;
    float ww = 0.0F;
    float gxw = 0.0F;
    float gyw = 0.0F;
    for (int x = 0; x < gx.cols; ++x) {
      const float v = a00 * r0[x] + a01 * r0[x + 1] + a10 * r1[x] + a11 * r1[x + 1];
      w += v;
      ww += v * v;
      gxw += ax[x] * v;
      gyw += ay[x] * v;
    }
    s.w += w;
    s.ww += ww;
    s.gxw += gxw;
    s.gyw += gyw;
  }
  *out = s;
  return true;
}

}  // namespace

cv::Point2d FrameRegistrar::refine(const cv::Mat& templ, const cv::Mat& reference,
                                   cv::Point template_tl, cv::Point2d offset_px) const {
  cv::Scharr(templ, gx_, CV_32F, 1, 0, 1.0 / 32.0);
  cv::Scharr(templ, gy_, CV_32F, 0, 1, 1.0 / 32.0);
  const double hxx = gx_.dot(gx_);
  const double hxy = gx_.dot(gy_);
  const double hyy = gy_.dot(gy_);
  const double det = hxx * hyy - hxy * hxy;
  if (det <= 1e-9 * (hxx * hyy + 1e-12)) {
    return offset_px;
  }
  const TemplateSums t = template_sums(templ, gx_, gy_);
  const double n = static_cast<double>(templ.total());
  cv::Point2d d = offset_px;
  for (int i = 0; i < options_.refine_iterations; ++i) {
    WarpSums w;
    if (!warp_sums(reference, cv::Point2d(template_tl.x + d.x, template_tl.y + d.y), gx_, gy_,
                   &w)) {
      return offset_px;
    }
    const double w_mean = w.w / n;
    const double w_var = w.ww / n - w_mean * w_mean;
    if (w_var <= 1e-12) {
      return offset_px;
    }
    // The error image is gain * warped + bias - template, with gain and bias matching the
    // template's mean and contrast; its dot products follow from the sums.
    const double gain = t.sd / std::sqrt(w_var);
    const double bias = t.mean - gain * w_mean;
    const double bx = gain * w.gxw + bias * t.gx - t.gxt;
    const double by = gain * w.gyw + bias * t.gy - t.gyt;
    const cv::Point2d step((hyy * bx - hxy * by) / det, (hxx * by - hxy * bx) / det);
    d -= step;
    if (std::hypot(step.x, step.y) < options_.refine_stop_px) {
      break;
    }
  }
  // A refinement that wanders off the NCC peak has locked onto something else.
  const bool sane = std::abs(d.x - offset_px.x) < 1.0 && std::abs(d.y - offset_px.y) < 1.0;
  return sane ? d : offset_px;
}

}  // namespace endoscan::pcle
