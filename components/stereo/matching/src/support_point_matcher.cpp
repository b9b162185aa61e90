#include "endoscan/stereo/support_point_matcher.hpp"

#include "cpu_features.hpp"
#include "row_bands.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace endoscan::stereo {
namespace {

/// Diagonal neighbours compared for a support point, and the margin they need.
constexpr int kDiagonal = 2;
constexpr int kSupportMargin = DescriptorImage::kMargin + kDiagonal;

#if defined(__SSE2__)
/// The four diagonal descriptors of a reference pixel, for SADs against another pixel's.
class Diagonals {
 public:
  explicit Diagonals(const std::uint8_t* const* r) : r0_(load(r[0])), r1_(load(r[1])), r2_(load(r[2])), r3_(load(r[3])) {}

  /// Sum of the four SADs against o[k] + offset, as two 64-bit halves.
  __m128i sad(const std::uint8_t* const* o, std::ptrdiff_t offset) const {
    // psadbw is symmetric; the loaded operand takes the result.
    return _mm_add_epi64(_mm_add_epi64(_mm_sad_epu8(load(o[0] + offset), r0_),
                                       _mm_sad_epu8(load(o[1] + offset), r1_)),
                         _mm_add_epi64(_mm_sad_epu8(load(o[2] + offset), r2_),
                                       _mm_sad_epu8(load(o[3] + offset), r3_)));
  }

 private:
  static __m128i load(const std::uint8_t* p) {
    return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  }

  __m128i r0_, r1_, r2_, r3_;
};
#endif

#if defined(ENDOSCAN_STEREO_AVX2)
/// Four 64-bit SAD sums over the four diagonals for the two disparities one 32-byte load
/// covers: the lower 128 bits belong to the pixel at the lower address.
class DiagonalPairs {
 public:
  __attribute__((target("avx2"))) explicit DiagonalPairs(const std::uint8_t* const* r)
      : r0_(broadcast(r[0])), r1_(broadcast(r[1])), r2_(broadcast(r[2])), r3_(broadcast(r[3])) {}

  __attribute__((target("avx2"))) __m256i sad(const std::uint8_t* const* o,
                                              std::ptrdiff_t offset) const {
    return _mm256_add_epi64(_mm256_add_epi64(_mm256_sad_epu8(load(o[0] + offset), r0_),
                                             _mm256_sad_epu8(load(o[1] + offset), r1_)),
                            _mm256_add_epi64(_mm256_sad_epu8(load(o[2] + offset), r2_),
                                             _mm256_sad_epu8(load(o[3] + offset), r3_)));
  }

 private:
  __attribute__((target("avx2"))) static __m256i broadcast(const std::uint8_t* p) {
    return _mm256_broadcastsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  }
  __attribute__((target("avx2"))) static __m256i load(const std::uint8_t* p) {
    return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  }

  __m256i r0_, r1_, r2_, r3_;
};

/// Costs of disparities [i, i + 8) in order. A cost is at most 4 x 16 x 255 = 16320 < 2^15, so
/// the four pair sums pack as 16-bit words into one register before the halves are added.
__attribute__((target("avx2"))) __m256i eight_costs(const DiagonalPairs& pairs,
                                                   const std::uint8_t* const* o,
                                                   std::ptrdiff_t offset, std::ptrdiff_t step) {
  // A load at the lower address of disparities (k, k + 1): k's for sign +1, k + 1's for -1.
  const std::ptrdiff_t base = offset + (step < 0 ? step : 0);
  const __m256i packed = _mm256_or_si256(
      _mm256_or_si256(pairs.sad(o, base), _mm256_slli_epi64(pairs.sad(o, base + 2 * step), 16)),
      _mm256_or_si256(_mm256_slli_epi64(pairs.sad(o, base + 4 * step), 32),
                      _mm256_slli_epi64(pairs.sad(o, base + 6 * step), 48)));
  const __m256i sums = _mm256_add_epi16(packed, _mm256_shuffle_epi32(packed, 0x4E));
  const __m128i low = _mm256_castsi256_si128(sums);
  const __m128i high = _mm256_extracti128_si256(sums, 1);
  return _mm256_cvtepu16_epi32(step > 0 ? _mm_unpacklo_epi16(low, high) : _mm_unpacklo_epi16(high, low));
}

/// diagonal_costs() with eight disparities per step; same costs, same first minimum.
__attribute__((target("avx2"))) int diagonal_costs_avx2(const std::uint8_t* const* r,
                                                        const std::uint8_t* const* o,
                                                        std::ptrdiff_t step, int count, int* costs) {
  const DiagonalPairs pairs(r);
  __m256i best8 = _mm256_set1_epi32(std::numeric_limits<std::int32_t>::max());
  __m256i index8 = _mm256_setzero_si256();
  __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  int i = 0;
  for (; i + 8 <= count; i += 8, lane = _mm256_add_epi32(lane, _mm256_set1_epi32(8))) {
    const __m256i cost = eight_costs(pairs, o, i * step, step);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(costs + i), cost);
    const __m256i smaller = _mm256_cmpgt_epi32(best8, cost);
    best8 = _mm256_blendv_epi8(best8, cost, smaller);
    index8 = _mm256_blendv_epi8(index8, lane, smaller);
  }
  alignas(32) std::int32_t lane_best[8];
  alignas(32) std::int32_t lane_index[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lane_best), best8);
  _mm256_store_si256(reinterpret_cast<__m256i*>(lane_index), index8);
  int best = 0;
  int best_cost = std::numeric_limits<int>::max();
  for (int l = 0; l < 8 && l < i; ++l) {
    const bool better = lane_best[l] < best_cost || (lane_best[l] == best_cost && lane_index[l] < best);
    best = better ? lane_index[l] : best;
    best_cost = better ? lane_best[l] : best_cost;
  }
  for (; i < count; ++i) {
    // The lower half is disparity i; the upper one (i - 1, or i + 1 still inside the row
    // since the other pixel keeps a margin of kSupportMargin) is ignored.
    const __m128i sum = _mm256_castsi256_si128(pairs.sad(o, i * step));
    const int cost = _mm_cvtsi128_si32(_mm_add_epi64(sum, _mm_unpackhi_epi64(sum, sum)));
    costs[i] = cost;
    best = cost < best_cost ? i : best;
    best_cost = std::min(cost, best_cost);
  }
  return best;
}
#endif

/// Costs of `count` consecutive disparities from d_first: SAD of the four diagonal
/// descriptors of `ref` at (u, v) against `other` at (u + sign * d, v). Returns the index of
/// the smallest (the first on ties).
int diagonal_costs(const DescriptorImage& ref, const DescriptorImage& other, int u, int v,
                   int sign, int d_first, int count, int* costs) {
  const int uo = u + sign * d_first;
  const std::uint8_t* r[4] = {ref.at(u - kDiagonal, v - kDiagonal), ref.at(u + kDiagonal, v - kDiagonal),
                              ref.at(u - kDiagonal, v + kDiagonal), ref.at(u + kDiagonal, v + kDiagonal)};
  const std::uint8_t* o[4] = {other.at(uo - kDiagonal, v - kDiagonal), other.at(uo + kDiagonal, v - kDiagonal),
                              other.at(uo - kDiagonal, v + kDiagonal), other.at(uo + kDiagonal, v + kDiagonal)};
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(sign) * DescriptorImage::kBytes;
#if defined(ENDOSCAN_STEREO_AVX2)
  if (has_avx2()) {
    return diagonal_costs_avx2(r, o, step, count, costs);
  }
#endif
  int best = 0;
#if defined(__SSE2__)
  const Diagonals refs(r);
  // Four disparities at a time; lane l keeps the first minimum of disparities l, l + 4, ...
  __m128i best4 = _mm_set1_epi32(std::numeric_limits<std::int32_t>::max());
  __m128i index4 = _mm_setzero_si128();
  __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  int i = 0;
  for (; i + 4 <= count; i += 4, lane = _mm_add_epi32(lane, _mm_set1_epi32(4))) {
    const std::ptrdiff_t offset = i * step;
    const __m128i a = _mm_or_si128(refs.sad(o, offset), _mm_slli_epi64(refs.sad(o, offset + step), 32));
    const __m128i b = _mm_or_si128(refs.sad(o, offset + 2 * step),
                                   _mm_slli_epi64(refs.sad(o, offset + 3 * step), 32));
    const __m128i cost = _mm_add_epi32(_mm_unpacklo_epi64(a, b), _mm_unpackhi_epi64(a, b));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(costs + i), cost);
    const __m128i smaller = _mm_cmpgt_epi32(best4, cost);
    best4 = _mm_or_si128(_mm_and_si128(smaller, cost), _mm_andnot_si128(smaller, best4));
    index4 = _mm_or_si128(_mm_and_si128(smaller, lane), _mm_andnot_si128(smaller, index4));
  }
  alignas(16) std::int32_t lane_best[4];
  alignas(16) std::int32_t lane_index[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(lane_best), best4);
  _mm_store_si128(reinterpret_cast<__m128i*>(lane_index), index4);
  int best_cost = std::numeric_limits<int>::max();
  for (int l = 0; l < 4 && l < i; ++l) {
    const bool better = lane_best[l] < best_cost || (lane_best[l] == best_cost && lane_index[l] < best);
    best = better ? lane_index[l] : best;
    best_cost = better ? lane_best[l] : best_cost;
  }
  for (; i < count; ++i) {
    const __m128i sum = refs.sad(o, i * step);
    const int cost = _mm_cvtsi128_si32(_mm_add_epi64(sum, _mm_unpackhi_epi64(sum, sum)));
    costs[i] = cost;
    best = cost < best_cost ? i : best;
    best_cost = std::min(cost, best_cost);
  }
#else
  for (int i = 0; i < count; ++i) {
    const std::ptrdiff_t offset = i * step;
    costs[i] = 0;
    for (int k = 0; k < 4; ++k) {
      costs[i] += descriptor_sad(r[k], o[k] + offset);
    }
    best = costs[i] < costs[best] ? i : best;
  }
#endif
  return best;
}

#if defined(ENDOSCAN_STEREO_AVX2)
__attribute__((target("avx2"))) __m256i load8(const int* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

/// smallest_local_minimum() over eight costs per step; returns the start of the unscanned tail.
__attribute__((target("avx2"))) int local_minimum_avx2(const int* costs, int begin, int end,
                                                       int& smallest) {
  __m256i smallest8 = _mm256_set1_epi32(smallest);
  int i = begin;
  for (; i + 8 <= end; i += 8) {
    const __m256i c = load8(costs + i);
    const __m256i above = _mm256_or_si256(_mm256_cmpgt_epi32(c, load8(costs + i - 1)),
                                          _mm256_cmpgt_epi32(c, load8(costs + i + 1)));
    smallest8 = _mm256_min_epi32(smallest8, _mm256_or_si256(c, _mm256_srli_epi32(above, 1)));
  }
  const __m128i four = _mm_min_epi32(_mm256_castsi256_si128(smallest8), _mm256_extracti128_si256(smallest8, 1));
  const __m128i two = _mm_min_epi32(four, _mm_shuffle_epi32(four, 0x4E));
  smallest = _mm_cvtsi128_si32(_mm_min_epi32(two, _mm_shuffle_epi32(two, 0xB1)));
  return i;
}
#endif

/// Smallest interior local minimum of costs[begin, end) (neighbours must exist).
int smallest_local_minimum(const int* costs, int begin, int end) {
  constexpr int kNone = std::numeric_limits<int>::max();
  int smallest = kNone;
  int i = begin;
#if defined(ENDOSCAN_STEREO_AVX2)
  if (has_avx2()) {
    i = local_minimum_avx2(costs, begin, end, smallest);
  } else
#endif
  {
#if defined(__SSE2__)
  // Costs are non-negative: OR-ing a lane with INT32_MAX turns a non-minimum into kNone.
  auto load = [costs](int at) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(costs + at)); };
  __m128i smallest4 = _mm_set1_epi32(kNone);
  for (; i + 4 <= end; i += 4) {
    const __m128i c = load(i);
    const __m128i above = _mm_or_si128(_mm_cmpgt_epi32(c, load(i - 1)), _mm_cmpgt_epi32(c, load(i + 1)));
    const __m128i value = _mm_or_si128(c, _mm_srli_epi32(above, 1));
    const __m128i smaller = _mm_cmpgt_epi32(smallest4, value);
    smallest4 = _mm_or_si128(_mm_and_si128(smaller, value), _mm_andnot_si128(smaller, smallest4));
  }
  alignas(16) std::int32_t lanes[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes), smallest4);
  smallest = std::min(std::min(lanes[0], lanes[1]), std::min(lanes[2], lanes[3]));
#endif
  }
  for (; i < end; ++i) {
    const int c = costs[i];
    const bool minimum = (c <= costs[i - 1]) & (c <= costs[i + 1]);
    smallest = std::min(smallest, minimum ? c : kNone);
  }
  return smallest;
}

}  // namespace

SupportPointMatcher::SupportPointMatcher(const ElasParameters& parameters)
    : parameters_(parameters) {}

void SupportPointMatcher::match(const DescriptorImage& left, const DescriptorImage& right,
                                int threads, cv::Mat& grid) const {
  const int step = parameters_.candidate_stepsize;
  grid.create((left.height() + step - 1) / step, (left.width() + step - 1) / step, CV_16SC1);
  for_row_bands(grid.rows, threads, [&](int begin, int end) {
    std::vector<int> costs;
    for (int row = begin; row < end; ++row) {
      auto* cells = grid.ptr<std::int16_t>(row);
      for (int col = 0; col < grid.cols; ++col) {
        cells[col] = static_cast<std::int16_t>(
            match_point(left, right, col * step, row * step, costs));
      }
    }
  });
}

int SupportPointMatcher::match_point(const DescriptorImage& left, const DescriptorImage& right,
                                     int u, int v, std::vector<int>& costs) const {
  const int d = best_disparity(left, right, u, v, -1, costs);
  if (d < 0) {
    return -1;
  }
  const int d_back = best_disparity(right, left, u - d, v, +1, costs);
  if (d_back < 0 || std::abs(d_back - d) > parameters_.lr_threshold) {
    return -1;
  }
  return d;
}

int SupportPointMatcher::best_disparity(const DescriptorImage& ref, const DescriptorImage& other,
                                        int u, int v, int sign,
                                        std::vector<int>& costs) const {
  const int width = ref.width();
  if (u < kSupportMargin || u >= width - kSupportMargin || v < kSupportMargin ||
      v >= ref.height() - kSupportMargin ||
      descriptor_texture(ref.at(u, v)) < parameters_.support_texture) {
    return -1;
  }
  // Disparities whose other pixel keeps its diagonal neighbours inside the image.
  const int d_first = parameters_.disp_min;
  const int d_last = std::min(parameters_.disp_max,
                              sign < 0 ? u - kSupportMargin : width - 1 - kSupportMargin - u);
  if (d_last < d_first) {
    return -1;
  }
  const int count = d_last - d_first + 1;
  costs.resize(static_cast<std::size_t>(count));
  const int best = diagonal_costs(ref, other, u, v, sign, d_first, count, costs.data());
  return is_unique(costs.data(), count, best) ? d_first + best : -1;
}

bool SupportPointMatcher::is_unique(const int* costs, int count, int best) const {
  // The best local minimum away from the best: its immediate neighbours belong to its own
  // basin (a tie with one of them is a half-pixel match, not an ambiguity).
  int second = std::min(smallest_local_minimum(costs, 1, std::min(best - 1, count - 1)),
                        smallest_local_minimum(costs, std::max(best + 2, 1), count - 1));
  if (best > 1 && costs[0] <= costs[1]) {
    second = std::min(second, costs[0]);
  }
  if (best < count - 2 && costs[count - 1] <= costs[count - 2]) {
    second = std::min(second, costs[count - 1]);
  }
  return second == std::numeric_limits<int>::max() ||
         static_cast<float>(costs[best]) < parameters_.support_threshold * static_cast<float>(second);
}

}  // namespace endoscan::stereo
