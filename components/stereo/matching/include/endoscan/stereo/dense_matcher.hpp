#pragma once
/// @file dense_matcher.hpp
/// ELAS step 6: per-pixel maximum a posteriori disparity under the triangulation's prior.

#include "endoscan/stereo/descriptor_image.hpp"
#include "endoscan/stereo/disparity_grid.hpp"
#include "endoscan/stereo/elas_parameters.hpp"
#include "endoscan/stereo/plane_triangulation.hpp"

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace endoscan::stereo {

/// The inputs of dense matching for one image: its descriptors and the other image's, the
/// direction of the match (the other pixel is u + sign * d: -1 for the left image, +1 for the
/// right), and that image's triangulation, triangle index map and candidate grid.
struct DenseMatchInput {
  const DescriptorImage* ref = nullptr;
  const DescriptorImage* other = nullptr;
  int sign = -1;
  const std::vector<DisparityPlane>* planes = nullptr;
  const cv::Mat* triangle_index = nullptr;
  const DisparityGrid* grid = nullptr;
};

/// One pixel's plane window: disparities [lo, hi] with the prior, table index of lo and the
/// table to use; other candidates up to d_hi without.
struct PixelWindow {
  int lo = 0;
  int hi = -1;
  int d_hi = -1;
  int index = 0;
  const int* prior = nullptr;
};

/// The windows of four neighbouring pixels, as lanes (internal to dense matching).
struct GroupWindows {
  static constexpr int kSize = 4;
  int lo[kSize] = {};
  int hi[kSize] = {};
  int d_hi[kSize] = {};
  int span[kSize] = {};  ///< hi - lo, -1 if empty
  bool valid[kSize] = {};
  const int* prior[kSize] = {};            ///< prior of lo, then every kLutSteps
  const std::uint8_t* ref[kSize] = {};     ///< the pixel's descriptor
  const std::uint8_t* other[kSize] = {};   ///< the other descriptor at lo
  std::ptrdiff_t stride = 0;               ///< bytes per disparity step in the other image
  int max_d_hi = -1;
  int min_d_hi = -1;  ///< over the valid lanes
  int max_span = -1;
};

/// For every pixel inside the triangulation, evaluates the grid cell's candidates and the
/// plane's disparity d_p +- r (r = max(ceil(sigma * sradius), 2)) by the centre descriptor's
/// SAD; candidates within r of the plane get the prior's bonus
/// (ln(gamma) - ln(gamma + exp(-dd^2 / (2 sigma^2)))) / beta, unless the plane is steep
/// (|a| >= 0.7 px/px, where the plane is an unreliable guide). The minimum cost wins. Pixels
/// below match_texture, outside the triangulation or without a candidate in range stay -1.
/// Output CV_32F, integer disparities. Rows are split into bands; stateless per call. With
/// SSE2, four neighbouring pixels of a cell row are matched together (one contiguous load per
/// candidate, (cost, d) packed into 32-bit lanes); the result is the same as pixel by pixel.
class DenseMatcher {
 public:
  explicit DenseMatcher(const ElasParameters& parameters);

  void match(const DenseMatchInput& input, int threads, cv::Mat& disparity) const;

 private:
  void match_rows(const DenseMatchInput& input, int row_begin, int row_end,
                  cv::Mat& disparity) const;
  /// `candidates`: the grid cell's list.
  int match_pixel(const DenseMatchInput& input, int u, int v, const std::int16_t* candidates,
                  int count) const;
  /// One pixel's window; false if the pixel is not matched at all.
  bool pixel_window(const DenseMatchInput& input, int u, int v, PixelWindow& window) const;
#if defined(__SSE2__)
  /// Pixels u0 .. u0 + 3 of one cell row at once, (cost, d) packed into 32-bit lanes; only
  /// when pack_bits_ > 0 (the cost range and disp_max fit). Writes out[u0 .. u0 + 3].
  void match_group(const DenseMatchInput& input, int u0, int v, const std::int16_t* candidates,
                   int count, float* out) const;
  /// Lanes (all ones) of pixels outside the triangulation or below match_texture.
  __m128i invalid_lanes(const DenseMatchInput& input, int u0, int v) const;
  void load_windows(const DenseMatchInput& input, int u0, int v, __m128i invalid,
                    GroupWindows& group) const;
  void finish_windows(const DenseMatchInput& input, int u0, int v, const std::int32_t* invalid,
                      const std::int32_t* gentle, const std::int32_t* index,
                      GroupWindows& group) const;
  /// Disparities of the group's valid pixels from their best packed keys.
  void store_group(__m128i keys, const GroupWindows& group, int u0, float* out) const;
#endif
  void init_packing();

  ElasParameters parameters_;
  int plane_radius_ = 2;
  int pack_bits_ = 0;     ///< bits of d in a packed key, 0: keys do not fit in 32 bits
  int cost_floor_ = 0;    ///< smallest fixed-point cost (the strongest prior bonus)
  static constexpr int kGroup = GroupWindows::kSize;
  static constexpr int kLutSteps = 16;  ///< prior lookup table resolution, steps per px
  static constexpr int kMaxSad = 16 * 255;  ///< largest descriptor SAD
  static constexpr int kCostScale = 16;  ///< fixed-point costs: SAD * 16 + prior * 16
  static constexpr int kCostOffset = 1 << 24;  ///< keeps packed costs positive
  static constexpr double kMaxBonus = 1e5;     ///< clamps the prior for extreme beta/gamma
  std::vector<int> prior_lut_;  ///< fixed-point prior at dd = i / kLutSteps - (radius + 1)
  std::vector<int> no_prior_;   ///< zeros, for steep planes
};

}  // namespace endoscan::stereo
