#include "endoscan/stereo/dense_matcher.hpp"

#include "cpu_features.hpp"
#include "fast_round.hpp"
#include "row_bands.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace endoscan::stereo {
namespace {

/// Planes steeper than this along rows make the prior a poor guide (ELAS applies it only
/// below this slope).
constexpr float kMaxPriorSlope = 0.7F;

}  // namespace

DenseMatcher::DenseMatcher(const ElasParameters& parameters) : parameters_(parameters) {
  plane_radius_ = std::max(static_cast<int>(std::ceil(parameters.sigma * parameters.sradius)), 2);
  const int size = (2 * plane_radius_ + 2) * kLutSteps + 1;
  prior_lut_.resize(static_cast<std::size_t>(size));
  no_prior_.assign(static_cast<std::size_t>(size), 0);
  const double two_sigma_sq = 2.0 * parameters.sigma * parameters.sigma;
  for (int i = 0; i < size; ++i) {
    const double delta = static_cast<double>(i) / kLutSteps - (plane_radius_ + 1);
    const double bonus = (std::log(parameters.gamma) -
                          std::log(parameters.gamma + std::exp(-delta * delta / two_sigma_sq))) /
                         parameters.beta;
    prior_lut_[static_cast<std::size_t>(i)] =
        static_cast<int>(std::lround(std::max(bonus, -kMaxBonus) * kCostScale));
  }
  init_packing();
}

void DenseMatcher::init_packing() {
#if defined(__SSE2__)
  // Packed key (cost - floor) << bits | d: ordering by key is ordering by cost, then by d.
  const int prior_min = std::min(0, *std::min_element(prior_lut_.begin(), prior_lut_.end()));
  const int prior_max = std::max(0, *std::max_element(prior_lut_.begin(), prior_lut_.end()));
  int bits = 1;
  while ((1 << bits) <= parameters_.disp_max) {
    ++bits;
  }
  const std::int64_t span = std::int64_t{kMaxSad} * kCostScale + prior_max - prior_min + 1;
  // The group path also relies on the prior being a bonus (never positive).
  if (prior_max <= 0 && (span << bits) < std::numeric_limits<std::int32_t>::max()) {
    pack_bits_ = bits;
    cost_floor_ = prior_min;
  }
#endif
}

void DenseMatcher::match(const DenseMatchInput& input, int threads, cv::Mat& disparity) const {
  disparity.create(input.ref->height(), input.ref->width(), CV_32FC1);
  for_row_bands(disparity.rows, threads,
                [&](int begin, int end) { match_rows(input, begin, end, disparity); });
}

void DenseMatcher::match_rows(const DenseMatchInput& input, int row_begin, int row_end,
                              cv::Mat& disparity) const {
  const int margin = DescriptorImage::kMargin;
  const int cell_px = input.grid->grid_size_px();
  for (int v = row_begin; v < row_end; ++v) {
    auto* out = disparity.ptr<float>(v);
    std::fill(out, out + disparity.cols, -1.0F);
    if (v < margin || v >= disparity.rows - margin) {
      continue;
    }
    // Cell by cell, so that each candidate list is looked up once per cell row.
    for (int cell_u = 0; cell_u < disparity.cols; cell_u += cell_px) {
      int count = 0;
      const std::int16_t* candidates = input.grid->candidates(cell_u, v, count);
      const int u_begin = std::max(cell_u, margin);
      const int u_end = std::min(cell_u + cell_px, disparity.cols - margin);
#if defined(__SSE2__)
      if (pack_bits_ > 0 && u_end - u_begin >= kGroup) {
        // The last group overlaps the previous one; its pixels come out the same.
        for (int u = u_begin; u < u_end; u += kGroup) {
          match_group(input, std::min(u, u_end - kGroup), v, candidates, count, out);
        }
        continue;
      }
#endif
      for (int u = u_begin; u < u_end; ++u) {
        out[u] = static_cast<float>(match_pixel(input, u, v, candidates, count));
      }
    }
  }
}

bool DenseMatcher::pixel_window(const DenseMatchInput& input, int u, int v,
                                PixelWindow& window) const {
  const int triangle = input.triangle_index->ptr<int>(v)[u];
  if (triangle < 0 || (parameters_.match_texture > 0 &&
                       descriptor_texture(input.ref->at(u, v)) < parameters_.match_texture)) {
    return false;
  }
  // Disparities whose other pixel has a descriptor.
  const int margin = DescriptorImage::kMargin;
  const int limit = input.sign < 0 ? u - margin : input.ref->width() - 1 - margin - u;
  window.d_hi = std::min(parameters_.disp_max, limit);
  const DisparityPlane& plane = (*input.planes)[static_cast<std::size_t>(triangle)];
  const float d_plane = plane.at(static_cast<float>(u), static_cast<float>(v));
  const int centre = round_to_int(d_plane);
  window.lo = std::max(parameters_.disp_min, centre - plane_radius_);
  window.hi = std::min(window.d_hi, centre + plane_radius_);
  window.prior = std::abs(plane.a) < kMaxPriorSlope ? prior_lut_.data() : no_prior_.data();
  // Lookup index of dd = d - d_plane, stepping one px per candidate.
  window.index = round_to_int(
      (static_cast<float>(window.lo + plane_radius_ + 1) - d_plane) * static_cast<float>(kLutSteps));
  return true;
}

int DenseMatcher::match_pixel(const DenseMatchInput& input, int u, int v,
                              const std::int16_t* candidates, int count) const {
  PixelWindow window;
  if (!pixel_window(input, u, v, window)) {
    return -1;
  }
  const std::uint8_t* ref = input.ref->at(u, v);
  const std::uint8_t* other_row = input.other->at(u, v);
  const int stride = input.sign * DescriptorImage::kBytes;
  // Costs in fixed point, packed above the disparity so that one integer minimum finds the
  // best (ties go to the smaller disparity) without a branch per candidate.
  std::uint64_t best = std::numeric_limits<std::uint64_t>::max();
  auto consider = [&](int d, int prior) {
    const int cost = descriptor_sad(ref, other_row + static_cast<std::ptrdiff_t>(d) * stride) * kCostScale + prior;
    const auto key = (static_cast<std::uint64_t>(cost + kCostOffset) << 32U) |
                     static_cast<std::uint32_t>(d);
    best = std::min(best, key);
  };
  int index = window.index;
  for (int d = window.lo; d <= window.hi; ++d, index += kLutSteps) {
    consider(d, window.prior[index]);
  }
  for (int i = 0; i < count; ++i) {
    const int d = candidates[i];
    if (d <= window.d_hi && (d < window.lo || d > window.hi)) {
      consider(d, 0);
    }
  }
  return best == std::numeric_limits<std::uint64_t>::max()
             ? -1
             : static_cast<int>(best & 0xFFFFFFFFU);
}

#if defined(__SSE2__)
namespace {

__m128i load16(const std::uint8_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); }

/// Four 16-byte SADs (each psadbw leaves two 64-bit halves) as four 32-bit lanes.
__m128i four_sads(__m128i s0, __m128i s1, __m128i s2, __m128i s3) {
  const __m128i a = _mm_or_si128(s0, _mm_slli_epi64(s1, 32));
  const __m128i b = _mm_or_si128(s2, _mm_slli_epi64(s3, 32));
  return _mm_add_epi32(_mm_unpacklo_epi64(a, b), _mm_unpackhi_epi64(a, b));
}

__m128i min_epi32(__m128i a, __m128i b) {
  const __m128i greater = _mm_cmpgt_epi32(a, b);
  return _mm_or_si128(_mm_and_si128(greater, b), _mm_andnot_si128(greater, a));
}

__m128i max_epi32(__m128i a, __m128i b) {
  const __m128i greater = _mm_cmpgt_epi32(a, b);
  return _mm_or_si128(_mm_and_si128(greater, a), _mm_andnot_si128(greater, b));
}

/// The planes of four lanes' triangles (a zero plane where there is none).
void gather_planes(const std::vector<DisparityPlane>& planes, __m128i triangle, float* a,
                   float* b, float* c) {
  alignas(16) std::int32_t index[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(index), triangle);
  for (int j = 0; j < 4; ++j) {
    const DisparityPlane plane =
        index[j] >= 0 ? planes[static_cast<std::size_t>(index[j])] : DisparityPlane{};
    a[j] = plane.a;
    b[j] = plane.b;
    c[j] = plane.c;
  }
}

/// Per-lane running minimum of packed keys (cost - floor) << bits | d; a lane whose `reject`
/// mask is set ignores the key.
class LaneMinimum {
 public:
  LaneMinimum(int bits, int cost_floor)
      : bits_(_mm_cvtsi32_si128(bits)), floor_(_mm_set1_epi32(cost_floor)) {}

  /// `sad`: raw SADs; `prior`: fixed-point priors; costs are SAD * 16 + prior.
  void consider(__m128i sad, __m128i prior, __m128i d, __m128i reject) {
    const __m128i cost = _mm_sub_epi32(_mm_add_epi32(_mm_slli_epi32(sad, 4), prior), floor_);
    // Rejected lanes become INT32_MAX, above every real key.
    const __m128i key = _mm_or_si128(_mm_or_si128(_mm_sll_epi32(cost, bits_), d),
                                     _mm_srli_epi32(reject, 1));
    const __m128i smaller = _mm_cmpgt_epi32(best_, key);
    best_ = _mm_or_si128(_mm_and_si128(smaller, key), _mm_andnot_si128(smaller, best_));
  }

  /// Without prior or rejection.
  void consider(__m128i sad, __m128i d) {
    const __m128i key = _mm_or_si128(_mm_sll_epi32(_mm_sub_epi32(_mm_slli_epi32(sad, 4), floor_), bits_), d);
    const __m128i smaller = _mm_cmpgt_epi32(best_, key);
    best_ = _mm_or_si128(_mm_and_si128(smaller, key), _mm_andnot_si128(smaller, best_));
  }

  __m128i best() const { return best_; }

 private:
  __m128i bits_;
  __m128i floor_;
  __m128i best_ = _mm_set1_epi32(std::numeric_limits<std::int32_t>::max());
};

/// consider_windows() when every lane's window has the same length: no lane runs past its
/// end, so nothing is clamped or rejected.
void consider_equal_windows(const GroupWindows& group, std::ptrdiff_t lut_steps,
                            LaneMinimum& minimum) {
  const __m128i r0 = load16(group.ref[0]), r1 = load16(group.ref[1]), r2 = load16(group.ref[2]),
                r3 = load16(group.ref[3]);
  __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.lo));
  const std::uint8_t* o0 = group.other[0];
  const std::uint8_t* o1 = group.other[1];
  const std::uint8_t* o2 = group.other[2];
  const std::uint8_t* o3 = group.other[3];
  const std::ptrdiff_t stride = group.stride;
  for (std::ptrdiff_t k = 0; k <= group.max_span; ++k, d = _mm_add_epi32(d, _mm_set1_epi32(1))) {
    const std::ptrdiff_t at = k * lut_steps;
    const __m128i prior = _mm_setr_epi32(group.prior[0][at], group.prior[1][at],
                                         group.prior[2][at], group.prior[3][at]);
    const std::ptrdiff_t offset = k * stride;
    minimum.consider(four_sads(_mm_sad_epu8(load16(o0 + offset), r0), _mm_sad_epu8(load16(o1 + offset), r1),
                               _mm_sad_epu8(load16(o2 + offset), r2), _mm_sad_epu8(load16(o3 + offset), r3)),
                     prior, d, _mm_setzero_si128());
  }
}

/// The plane windows of a group, offset k of every pixel's window at a time.
void consider_windows(const GroupWindows& group, std::ptrdiff_t lut_steps, LaneMinimum& minimum) {
  if (group.span[0] == group.max_span && group.span[1] == group.max_span &&
      group.span[2] == group.max_span && group.span[3] == group.max_span) {
    consider_equal_windows(group, lut_steps, minimum);
    return;
  }
  const __m128i r0 = load16(group.ref[0]), r1 = load16(group.ref[1]), r2 = load16(group.ref[2]),
                r3 = load16(group.ref[3]);
  const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.lo));
  const __m128i span = _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.span));
  int last[GroupWindows::kSize];
  for (int j = 0; j < GroupWindows::kSize; ++j) {
    last[j] = std::max(group.span[j], 0);
  }
  for (int k = 0; k <= group.max_span; ++k) {
    // Lanes past their own window re-read their last entry (in range) and are rejected.
    std::ptrdiff_t step[GroupWindows::kSize];
    for (int j = 0; j < GroupWindows::kSize; ++j) {
      step[j] = std::min(k, last[j]);
    }
    auto sad = [&](__m128i r, int j) {
      return _mm_sad_epu8(load16(group.other[j] + step[j] * group.stride), r);
    };
    const __m128i prior = _mm_setr_epi32(
        group.prior[0][step[0] * lut_steps], group.prior[1][step[1] * lut_steps],
        group.prior[2][step[2] * lut_steps], group.prior[3][step[3] * lut_steps]);
    const __m128i kk = _mm_set1_epi32(k);
    minimum.consider(four_sads(sad(r0, 0), sad(r1, 1), sad(r2, 2), sad(r3, 3)), prior,
                     _mm_add_epi32(lo, kk), _mm_cmpgt_epi32(kk, span));
  }
}

#if defined(ENDOSCAN_STEREO_AVX2)
/// A group's candidate disparities (ascending, all <= the largest d_hi) and what scores them.
struct CandidateRun {
  const std::uint8_t* ref = nullptr;    ///< the four reference descriptors, contiguous
  const std::uint8_t* other = nullptr;  ///< the other descriptors at d = 0
  std::ptrdiff_t stride = 0;
  const std::int16_t* d = nullptr;
  int count = 0;
  const int* d_hi = nullptr;  ///< per pixel; -1 for an invalid one
  int bits = 0;
  int cost_floor = 0;
};

__attribute__((target("avx2"))) __m256i load32(const std::uint8_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

/// SAD halves of one candidate for the four pixels: 32-bit words (0l, 2l, 0h, 2h | 1l, 3l, 1h, 3h).
__attribute__((target("avx2"))) __m256i candidate_sads(__m256i r01, __m256i r23, const std::uint8_t* o) {
  return _mm256_or_si256(_mm256_sad_epu8(load32(o), r01),
                         _mm256_slli_epi64(_mm256_sad_epu8(load32(o + 32), r23), 32));
}

/// The group's candidate loop two candidates a step, as LaneMinimum::consider() with the
/// d > d_hi rejection: per pixel, the smallest packed key (INT32_MAX for none).
__attribute__((target("avx2"))) __m128i candidate_minimum_avx2(const CandidateRun& run) {
  const __m256i r01 = load32(run.ref);
  const __m256i r23 = load32(run.ref + 32);
  // Lanes hold (pixel, candidate) = (0,a) (2,a) (0,b) (2,b) | (1,a) (3,a) (1,b) (3,b).
  const int* h = run.d_hi;
  const __m256i d_hi = _mm256_setr_epi32(h[0], h[2], h[0], h[2], h[1], h[3], h[1], h[3]);
  const __m128i bits = _mm_cvtsi32_si128(run.bits);
  const __m256i floor = _mm256_set1_epi32(run.cost_floor);
  __m256i best = _mm256_set1_epi32(std::numeric_limits<std::int32_t>::max());
  for (int i = 0; i < run.count; i += 2) {
    const int a = run.d[i];
    const int b = run.d[std::min(i + 1, run.count - 1)];  // an odd last one twice
    const __m256i x = candidate_sads(r01, r23, run.other + a * run.stride);
    const __m256i y = candidate_sads(r01, r23, run.other + b * run.stride);
    const __m256i sad = _mm256_add_epi32(_mm256_unpacklo_epi64(x, y), _mm256_unpackhi_epi64(x, y));
    const __m256i d = _mm256_setr_epi32(a, a, b, b, a, a, b, b);
    const __m256i cost = _mm256_sub_epi32(_mm256_slli_epi32(sad, 4), floor);
    const __m256i key = _mm256_or_si256(_mm256_or_si256(_mm256_sll_epi32(cost, bits), d),
                                        _mm256_srli_epi32(_mm256_cmpgt_epi32(d, d_hi), 1));
    best = _mm256_min_epi32(best, key);
  }
  const __m128i low = _mm256_castsi256_si128(best);
  const __m128i high = _mm256_extracti128_si256(best, 1);
  const __m128i even = _mm_min_epi32(low, _mm_shuffle_epi32(low, 0x4E));     // pixels 0, 2
  const __m128i odd = _mm_min_epi32(high, _mm_shuffle_epi32(high, 0x4E));    // pixels 1, 3
  return _mm_unpacklo_epi32(even, odd);
}
#endif
}  // namespace

void DenseMatcher::match_group(const DenseMatchInput& input, int u0, int v,
                               const std::int16_t* candidates, int count, float* out) const {
  static_assert(kCostScale == 16, "LaneMinimum scales the SAD by a shift of 4");
  const __m128i invalid = invalid_lanes(input, u0, v);
  if (_mm_movemask_epi8(invalid) == 0xFFFF) {
    std::fill(out + u0, out + u0 + kGroup, -1.0F);
    return;
  }
  GroupWindows group;
  load_windows(input, u0, v, invalid, group);
  LaneMinimum minimum(pack_bits_, cost_floor_);
  consider_windows(group, kLutSteps, minimum);
  // The same candidate list for all four pixels: one contiguous run of other descriptors.
  const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(input.sign) * DescriptorImage::kBytes;
  const std::uint8_t* ref = input.ref->at(u0, v);
  const __m128i r0 = load16(ref), r1 = load16(ref + 16), r2 = load16(ref + 32), r3 = load16(ref + 48);
  const __m128i d_hi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(group.d_hi));
  const std::uint8_t* other = input.other->at(u0, v);
  auto sads = [&](int d) {
    const std::uint8_t* o = other + d * stride;
    return four_sads(_mm_sad_epu8(load16(o), r0), _mm_sad_epu8(load16(o + 16), r1),
                     _mm_sad_epu8(load16(o + 32), r2), _mm_sad_epu8(load16(o + 48), r3));
  };
  // Candidates inside a pixel's window need no exclusion: the window already gave them a
  // prior, which is never positive, so the same d without it cannot win. Up to the smallest
  // d_hi every lane takes every candidate; invalid lanes are dropped at the end.
#if defined(ENDOSCAN_STEREO_AVX2)
  if (has_avx2()) {
    int run_count = 0;
    while (run_count < count && candidates[run_count] <= group.max_d_hi) {
      ++run_count;
    }
    const CandidateRun run{ref, other, stride, candidates, run_count, group.d_hi, pack_bits_, cost_floor_};
    store_group(min_epi32(minimum.best(), candidate_minimum_avx2(run)), group, u0, out);
    return;
  }
#endif
  int i = 0;
  for (; i < count && candidates[i] <= group.min_d_hi; ++i) {
    minimum.consider(sads(candidates[i]), _mm_set1_epi32(candidates[i]));
  }
  for (; i < count && candidates[i] <= group.max_d_hi; ++i) {
    const __m128i d = _mm_set1_epi32(candidates[i]);
    minimum.consider(sads(candidates[i]), _mm_setzero_si128(), d, _mm_cmpgt_epi32(d, d_hi));
  }
  store_group(minimum.best(), group, u0, out);
}

void DenseMatcher::store_group(__m128i keys, const GroupWindows& group, int u0, float* out) const {
  alignas(16) std::int32_t best[kGroup];
  _mm_store_si128(reinterpret_cast<__m128i*>(best), keys);
  for (int j = 0; j < kGroup; ++j) {
    const bool found = group.valid[j] && best[j] != std::numeric_limits<std::int32_t>::max();
    out[u0 + j] = found ? static_cast<float>(best[j] & ((1 << pack_bits_) - 1)) : -1.0F;
  }
}

__m128i DenseMatcher::invalid_lanes(const DenseMatchInput& input, int u0, int v) const {
  const __m128i triangle =
      _mm_loadu_si128(reinterpret_cast<const __m128i*>(input.triangle_index->ptr<int>(v) + u0));
  __m128i invalid = _mm_cmpgt_epi32(_mm_setzero_si128(), triangle);
  if (parameters_.match_texture > 0) {
    const std::uint8_t* ref = input.ref->at(u0, v);
    const __m128i flat = _mm_set1_epi8(static_cast<char>(0x80));
    const __m128i texture =
        four_sads(_mm_sad_epu8(load16(ref), flat), _mm_sad_epu8(load16(ref + 16), flat),
                  _mm_sad_epu8(load16(ref + 32), flat), _mm_sad_epu8(load16(ref + 48), flat));
    invalid = _mm_or_si128(invalid,
                           _mm_cmpgt_epi32(_mm_set1_epi32(parameters_.match_texture), texture));
  }
  return invalid;
}

void DenseMatcher::load_windows(const DenseMatchInput& input, int u0, int v, __m128i invalid,
                                GroupWindows& group) const {
  // pixel_window() for four pixels in lanes, with the same float operations in the same order.
  const __m128i triangle =
      _mm_loadu_si128(reinterpret_cast<const __m128i*>(input.triangle_index->ptr<int>(v) + u0));
  alignas(16) float a[kGroup], b[kGroup], c[kGroup];
  gather_planes(*input.planes, triangle, a, b, c);
  const __m128 plane_a = _mm_load_ps(a);
  const __m128i u = _mm_add_epi32(_mm_set1_epi32(u0), _mm_setr_epi32(0, 1, 2, 3));
  const __m128 d_plane = _mm_add_ps(
      _mm_add_ps(_mm_mul_ps(plane_a, _mm_cvtepi32_ps(u)),
                 _mm_mul_ps(_mm_load_ps(b), _mm_set1_ps(static_cast<float>(v)))),
      _mm_load_ps(c));
  const __m128i centre = _mm_cvtps_epi32(d_plane);
  const int margin = DescriptorImage::kMargin;
  const __m128i limit =
      input.sign < 0 ? _mm_sub_epi32(u, _mm_set1_epi32(margin))
                     : _mm_sub_epi32(_mm_set1_epi32(input.ref->width() - 1 - margin), u);
  const __m128i radius = _mm_set1_epi32(plane_radius_);
  const __m128i d_hi = min_epi32(_mm_set1_epi32(parameters_.disp_max), limit);
  const __m128i lo = max_epi32(_mm_set1_epi32(parameters_.disp_min), _mm_sub_epi32(centre, radius));
  const __m128i hi = min_epi32(d_hi, _mm_add_epi32(centre, radius));
  const __m128i index = _mm_cvtps_epi32(_mm_mul_ps(
      _mm_sub_ps(_mm_cvtepi32_ps(_mm_add_epi32(lo, _mm_set1_epi32(plane_radius_ + 1))), d_plane),
      _mm_set1_ps(static_cast<float>(kLutSteps))));
  const __m128 abs_a = _mm_and_ps(plane_a, _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF)));
  const __m128i gentle = _mm_castps_si128(_mm_cmplt_ps(abs_a, _mm_set1_ps(kMaxPriorSlope)));
  // Invalid lanes: an empty window at d = 0, nothing in range.
  const __m128i lo_out = _mm_andnot_si128(invalid, lo);
  const __m128i hi_out = _mm_or_si128(_mm_andnot_si128(invalid, hi), invalid);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(group.lo), lo_out);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(group.hi), hi_out);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(group.d_hi), _mm_or_si128(_mm_andnot_si128(invalid, d_hi), invalid));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(group.span),
                   max_epi32(_mm_sub_epi32(hi_out, lo_out), _mm_set1_epi32(-1)));
  alignas(16) std::int32_t lane_invalid[kGroup], lane_gentle[kGroup], lane_index[kGroup];
  _mm_store_si128(reinterpret_cast<__m128i*>(lane_invalid), invalid);
  _mm_store_si128(reinterpret_cast<__m128i*>(lane_gentle), _mm_andnot_si128(invalid, gentle));
  _mm_store_si128(reinterpret_cast<__m128i*>(lane_index), _mm_andnot_si128(invalid, index));
  finish_windows(input, u0, v, lane_invalid, lane_gentle, lane_index, group);
}

void DenseMatcher::finish_windows(const DenseMatchInput& input, int u0, int v,
                                  const std::int32_t* invalid, const std::int32_t* gentle,
                                  const std::int32_t* index, GroupWindows& group) const {
  const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(input.sign) * DescriptorImage::kBytes;
  const std::uint8_t* ref = input.ref->at(u0, v);
  const std::uint8_t* other = input.other->at(u0, v);
  const int* prior = prior_lut_.data();
  const int* no_prior = no_prior_.data();
  int max_d_hi = -1;
  int min_d_hi = std::numeric_limits<int>::max();
  int max_span = -1;
  for (int j = 0; j < kGroup; ++j) {
    group.valid[j] = invalid[j] == 0;
    group.prior[j] = (gentle[j] != 0 ? prior : no_prior) + index[j];
    const std::ptrdiff_t offset = static_cast<std::ptrdiff_t>(j) * DescriptorImage::kBytes;
    group.ref[j] = ref + offset;
    // Reads stay at the pixel itself for an empty window.
    group.other[j] =
        other + offset + (group.span[j] >= 0 ? group.lo[j] * stride : 0);
    max_d_hi = std::max(max_d_hi, group.d_hi[j]);
    min_d_hi = group.valid[j] ? std::min(min_d_hi, group.d_hi[j]) : min_d_hi;
    max_span = std::max(max_span, group.span[j]);
  }
  group.max_d_hi = max_d_hi;
  group.min_d_hi = std::min(min_d_hi, max_d_hi);  // all invalid: none
  group.max_span = max_span;
  group.stride = stride;
}
#endif

}  // namespace endoscan::stereo
