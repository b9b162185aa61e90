#include "endoscan/pcle/frame_registrar.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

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
    // The low-pass is smooth: a quarter-resolution blur, bilinearly enlarged, costs a
    // fraction of a full-resolution one with a 120-tap kernel.
    cv::resize(core_removed, small_, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
    cv::GaussianBlur(small_, small_, cv::Size(), options_.normalise_sigma_px / 4.0);
    cv::resize(small_, low_, core_removed.size(), 0, 0, cv::INTER_LINEAR);
    cv::max(low_, 1.0, low_);  // the dark outside of the disc
    cv::divide(core_removed, low_, out.full, 100.0);
  }
  cv::pyrDown(out.full, out.half);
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
      bounds_of(reference.half);
  const cv::Point fallback(static_cast<int>(std::lround(predicted_px.x)),
                           static_cast<int>(std::lround(predicted_px.y)));
  if (window.width < th + 2 || window.height < th + 2) {
    return fallback;
  }
  cv::Mat score;
  cv::matchTemplate(reference.half(window), current.half(cv::Rect(tl_h, cv::Size(th, th))),
                    score, cv::TM_CCOEFF_NORMED);
  cv::Point peak;
  cv::minMaxLoc(score, nullptr, nullptr, nullptr, &peak);
  return (window.tl() + peak) * 2 - template_tl;
}

PairMatch FrameRegistrar::fine(const cv::Mat& current, const cv::Mat& reference,
                               cv::Point template_tl, cv::Point offset_px) const {
  // Hill-climb: a peak on the border of the searched square may not be the peak, so the
  // square is moved onto it (a poor prediction costs a few more small searches).
  PairMatch m;
  cv::Point offset = offset_px;
  for (int attempt = 0; attempt <= options_.fine_recentre_steps; ++attempt) {
    bool on_border = false;
    m = fine_once(current, reference, template_tl, offset, &on_border);
    if (!m.found || !on_border) {
      break;
    }
    offset = cv::Point(static_cast<int>(std::lround(m.offset_px.x)),
                       static_cast<int>(std::lround(m.offset_px.y)));
  }
  return m;
}

PairMatch FrameRegistrar::fine_once(const cv::Mat& current, const cv::Mat& reference,
                                    cv::Point template_tl, cv::Point offset_px,
                                    bool* on_border) const {
  const int t = options_.template_px;
  const int r = options_.fine_search_px;
  const int f = r + 2;  // +2: the sharpness ring around any peak
  const cv::Point expected = template_tl + offset_px;
  const cv::Rect wanted(expected.x - f, expected.y - f, t + 2 * f, t + 2 * f);
  const cv::Rect window = wanted & bounds_of(reference);
  PairMatch m;
  if (window.width < t + 5 || window.height < t + 5) {
    return m;
  }
  cv::Mat& score = score_;
  cv::matchTemplate(reference(window), current(cv::Rect(template_tl, cv::Size(t, t))), score,
                    cv::TM_CCOEFF_NORMED);
  // The peak is searched only over the fine radius; the outer ring serves the sharpness.
  const cv::Rect inner = cv::Rect(2, 2, score.cols - 4, score.rows - 4);
  double peak_ncc = 0.0;
  cv::Point peak;
  cv::minMaxLoc(score(inner), nullptr, &peak_ncc, nullptr, &peak);
  *on_border = window == wanted && (peak.x == 0 || peak.y == 0 || peak.x == inner.width - 1 ||
                                    peak.y == inner.height - 1);
  peak += inner.tl();
  const auto at = [&score](int x, int y) { return static_cast<double>(score.at<float>(y, x)); };
  const double sub_x = parabola_peak(at(peak.x - 1, peak.y), peak_ncc, at(peak.x + 1, peak.y));
  const double sub_y = parabola_peak(at(peak.x, peak.y - 1), peak_ncc, at(peak.x, peak.y + 1));
  const double ring = (at(peak.x - 2, peak.y) + at(peak.x + 2, peak.y) +
                       at(peak.x, peak.y - 2) + at(peak.x, peak.y + 2)) / 4.0;
  const cv::Point whole = window.tl() + peak - template_tl;
  m.found = true;
  m.ncc = peak_ncc;
  m.sharpness = peak_ncc - ring;
  m.offset_px = cv::Point2d(whole.x + sub_x, whole.y + sub_y);
  return m;
}

cv::Point2d FrameRegistrar::refine(const cv::Mat& templ, const cv::Mat& reference,
                                   cv::Point template_tl, cv::Point2d offset_px) const {
  cv::Mat gx;
  cv::Mat gy;
  cv::Scharr(templ, gx, CV_32F, 1, 0, 1.0 / 32.0);
  cv::Scharr(templ, gy, CV_32F, 0, 1, 1.0 / 32.0);
  const double hxx = gx.dot(gx);
  const double hxy = gx.dot(gy);
  const double hyy = gy.dot(gy);
  const double det = hxx * hyy - hxy * hxy;
  if (det <= 1e-9 * (hxx * hyy + 1e-12)) {
    return offset_px;
  }
  cv::Scalar t_mean;
  cv::Scalar t_sd;
  cv::meanStdDev(templ, t_mean, t_sd);
  const double half = (templ.cols - 1) / 2.0;
  cv::Point2d d = offset_px;
  cv::Mat warped;
  cv::Mat error;
  for (int i = 0; i < options_.refine_iterations; ++i) {
    const cv::Point2f centre(static_cast<float>(template_tl.x + d.x + half),
                             static_cast<float>(template_tl.y + d.y + half));
    cv::getRectSubPix(reference, templ.size(), centre, warped, CV_32F);
    cv::Scalar w_mean;
    cv::Scalar w_sd;
    cv::meanStdDev(warped, w_mean, w_sd);
    if (w_sd[0] <= 1e-6) {
      return offset_px;
    }
    const double gain = t_sd[0] / w_sd[0];
    warped.convertTo(error, CV_32F, gain, t_mean[0] - gain * w_mean[0]);
    error -= templ;
    const double bx = gx.dot(error);
    const double by = gy.dot(error);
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
