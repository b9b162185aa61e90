#pragma once
/// @file descriptor_image.hpp
/// ELAS's per-pixel descriptor: 16 bytes of Sobel responses sampled around the pixel.

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace endoscan::stereo {

/// Sum of absolute differences of two 16-byte descriptors (one psadbw on x86).
inline int descriptor_sad(const std::uint8_t* a, const std::uint8_t* b) {
#if defined(__SSE2__)
  const __m128i sad = _mm_sad_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a)),
                                   _mm_loadu_si128(reinterpret_cast<const __m128i*>(b)));
  return _mm_cvtsi128_si32(sad) + _mm_extract_epi16(sad, 4);
#else
  int sum = 0;
  for (int i = 0; i < 16; ++i) {
    sum += std::abs(static_cast<int>(a[i]) - static_cast<int>(b[i]));
  }
  return sum;
#endif
}

/// Texture of a descriptor: sum |byte - 128| (0 on a flat patch).
inline int descriptor_texture(const std::uint8_t* a) {
  static constexpr std::uint8_t kFlat[16] = {128, 128, 128, 128, 128, 128, 128, 128,
                                             128, 128, 128, 128, 128, 128, 128, 128};
  return descriptor_sad(a, kFlat);
}

/// The descriptors of one grey image. Sobel responses du, dv (3x3 kernels) are stored as
/// saturated bytes floor(response / 4) + 128; pixel (u, v)'s descriptor is du at (0,-2) (-2,-1) (0,-1)
/// (2,-1) (-1,0) (0,0) (0,0) (1,0) (-2,1) (0,1) (2,1) (0,2) and dv at (0,-1) (-1,0) (1,0)
/// (0,1) relative to it (offsets (du, dv) in px), contiguous, so a matching cost is one SAD.
/// Descriptors exist for pixels at least kMargin from the border (zero bytes elsewhere).
/// Vectorised (OpenCV universal intrinsics: Sobel 16 pixels at a time, the descriptor bytes
/// of 16 pixels by one 16x16 byte transpose) with a scalar tail. Keeps its buffers.
class DescriptorImage {
 public:
  static constexpr int kBytes = 16;
  static constexpr int kMargin = 3;

  /// `gray`: CV_8UC1, at least 7x7. Rows are split into `threads` bands.
  void compute(const cv::Mat& gray, int threads = 1);

  const std::uint8_t* at(int u, int v) const { return data_.ptr<std::uint8_t>(v) + static_cast<std::ptrdiff_t>(u) * kBytes;
  }
  int width() const { return width_; }
  int height() const { return height_; }
  /// The Sobel bytes (CV_8UC1, 128 = no gradient), exposed for tests.
  const cv::Mat& du_bytes() const { return du_; }
  const cv::Mat& dv_bytes() const { return dv_; }

 private:
  void sobel_rows(const cv::Mat& gray, int row_begin, int row_end);
  void descriptor_rows(int row_begin, int row_end);

  cv::Mat du_, dv_;
  cv::Mat data_;  ///< height rows of width * 16 bytes
  int width_ = 0;
  int height_ = 0;
};

}  // namespace endoscan::stereo
