#include "endoscan/stereo/descriptor_image.hpp"

#include "row_bands.hpp"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cstddef>

namespace endoscan::stereo {
namespace {

/// floor(response / 4) + 128, saturated (an arithmetic shift, as the vector path does).
std::uint8_t to_byte(int response) {
  const int quarter = response >= 0 ? response / 4 : -((3 - response) / 4);
  return static_cast<std::uint8_t>(std::clamp(quarter + 128, 0, 255));
}

#if CV_SIMD128
/// Sobel bytes of 16 consecutive pixels from u (needs u - 1 >= 0 and u + 16 < width).
void sobel_block(const std::uint8_t* up, const std::uint8_t* mid, const std::uint8_t* down,
                 int u, std::uint8_t* du, std::uint8_t* dv) {
  using cv::v_int16x8;
  auto halves = [](const std::uint8_t* p, v_int16x8& lo, v_int16x8& hi) {
    cv::v_uint16x8 a, b;
    cv::v_expand(cv::v_load(p), a, b);
    lo = cv::v_reinterpret_as_s16(a);
    hi = cv::v_reinterpret_as_s16(b);
  };
  v_int16x8 ul[2], ur[2], uc[2], ml[2], mr[2], dl[2], dr[2], dc[2];
  halves(up + u - 1, ul[0], ul[1]);
  halves(up + u + 1, ur[0], ur[1]);
  halves(up + u, uc[0], uc[1]);
  halves(mid + u - 1, ml[0], ml[1]);
  halves(mid + u + 1, mr[0], mr[1]);
  halves(down + u - 1, dl[0], dl[1]);
  halves(down + u + 1, dr[0], dr[1]);
  halves(down + u, dc[0], dc[1]);
  const v_int16x8 offset = cv::v_setall_s16(128);
  v_int16x8 gu[2], gv[2];
  for (int h = 0; h < 2; ++h) {
    const v_int16x8 side = mr[h] - ml[h];
    gu[h] = (ur[h] - ul[h]) + side + side + (dr[h] - dl[h]);
    const v_int16x8 centre = dc[h] - uc[h];
    gv[h] = (dl[h] - ul[h]) + centre + centre + (dr[h] - ur[h]);
    gu[h] = cv::v_shr<2>(gu[h]) + offset;
    gv[h] = cv::v_shr<2>(gv[h]) + offset;
  }
  cv::v_store(du + u, cv::v_pack_u(gu[0], gu[1]));
  cv::v_store(dv + u, cv::v_pack_u(gv[0], gv[1]));
}

/// Descriptors of 16 consecutive pixels from u: the 16 byte rows (one per descriptor byte,
/// 16 pixels each) are loaded and transposed. Four rounds of interleaving row k with row
/// k + 8 rotate the 8-bit (row, column) index by one bit each, i.e. transpose a 16x16 block.
void descriptor_block(const std::uint8_t* const rows[16], const int offsets[16], int u,
                      std::uint8_t* out) {
  cv::v_uint8x16 x[16], y[16];
  for (int k = 0; k < 16; ++k) {
    x[k] = cv::v_load(rows[k] + u + offsets[k]);
  }
  for (int round = 0; round < 4; ++round) {
    for (std::size_t k = 0; k < 8; ++k) {
      cv::v_zip(x[k], x[k + 8], y[2 * k], y[2 * k + 1]);
    }
    std::copy(y, y + 16, x);
  }
  for (int k = 0; k < 16; ++k) {
    cv::v_store(out + static_cast<std::ptrdiff_t>(u + k) * DescriptorImage::kBytes, x[k]);
  }
}
#endif

}  // namespace

void DescriptorImage::compute(const cv::Mat& gray, int threads) {
  CV_Assert(gray.type() == CV_8UC1 && gray.cols >= 2 * kMargin + 1 &&
            gray.rows >= 2 * kMargin + 1);
  width_ = gray.cols;
  height_ = gray.rows;
  du_.create(gray.size(), CV_8UC1);
  dv_.create(gray.size(), CV_8UC1);
  data_.create(height_, width_ * kBytes, CV_8UC1);
  // Border rows: no gradient, no descriptor.
  du_.row(0).setTo(128);
  du_.row(height_ - 1).setTo(128);
  dv_.row(0).setTo(128);
  dv_.row(height_ - 1).setTo(128);
  data_.rowRange(0, kMargin).setTo(0);
  data_.rowRange(height_ - kMargin, height_).setTo(0);
  // Sobel rows first (descriptors read two rows either side), then descriptors.
  for_row_bands(height_ - 2, threads,
                [&](int begin, int end) { sobel_rows(gray, begin + 1, end + 1); });
  for_row_bands(height_ - 2 * kMargin, threads, [&](int begin, int end) {
    descriptor_rows(begin + kMargin, end + kMargin);
  });
}

void DescriptorImage::sobel_rows(const cv::Mat& gray, int row_begin, int row_end) {
  for (int v = row_begin; v < row_end; ++v) {
    const std::uint8_t* up = gray.ptr<std::uint8_t>(v - 1);
    const std::uint8_t* mid = gray.ptr<std::uint8_t>(v);
    const std::uint8_t* down = gray.ptr<std::uint8_t>(v + 1);
    std::uint8_t* du = du_.ptr<std::uint8_t>(v);
    std::uint8_t* dv = dv_.ptr<std::uint8_t>(v);
    du[0] = dv[0] = du[width_ - 1] = dv[width_ - 1] = 128;
    int u = 1;
#if CV_SIMD128
    for (; u + 16 < width_; u += 16) {
      sobel_block(up, mid, down, u, du, dv);
    }
#endif
    for (; u < width_ - 1; ++u) {
      const int gu = (up[u + 1] - up[u - 1]) + 2 * (mid[u + 1] - mid[u - 1]) +
                     (down[u + 1] - down[u - 1]);
      const int gv = (down[u - 1] - up[u - 1]) + 2 * (down[u] - up[u]) +
                     (down[u + 1] - up[u + 1]);
      du[u] = to_byte(gu);
      dv[u] = to_byte(gv);
    }
  }
}

void DescriptorImage::descriptor_rows(int row_begin, int row_end) {
  for (int v = row_begin; v < row_end; ++v) {
    const std::uint8_t* du_m2 = du_.ptr<std::uint8_t>(v - 2);
    const std::uint8_t* du_m1 = du_.ptr<std::uint8_t>(v - 1);
    const std::uint8_t* du_0 = du_.ptr<std::uint8_t>(v);
    const std::uint8_t* du_p1 = du_.ptr<std::uint8_t>(v + 1);
    const std::uint8_t* du_p2 = du_.ptr<std::uint8_t>(v + 2);
    const std::uint8_t* dv_m1 = dv_.ptr<std::uint8_t>(v - 1);
    const std::uint8_t* dv_0 = dv_.ptr<std::uint8_t>(v);
    const std::uint8_t* dv_p1 = dv_.ptr<std::uint8_t>(v + 1);
    std::uint8_t* out = data_.ptr<std::uint8_t>(v);
    const std::ptrdiff_t row_bytes = static_cast<std::ptrdiff_t>(width_) * kBytes;
    const std::ptrdiff_t margin_bytes = static_cast<std::ptrdiff_t>(kMargin) * kBytes;
    std::fill(out, out + margin_bytes, std::uint8_t{0});
    std::fill(out + row_bytes - margin_bytes, out + row_bytes, std::uint8_t{0});
    int u = kMargin;
#if CV_SIMD128
    // Byte k of the descriptor comes from rows[k] at column u + offsets[k] (the layout above).
    const std::uint8_t* const rows[16] = {du_m2, du_m1, du_m1, du_m1, du_0,  du_0,  du_0,  du_0,
                                          du_p1, du_p1, du_p1, du_p2, dv_m1, dv_0,  dv_0,  dv_p1};
    static constexpr int kOffsets[16] = {0, -2, 0, 2, -1, 0, 0, 1, -2, 0, 2, 0, 0, -1, 1, 0};
    for (; u + 16 <= width_ - kMargin; u += 16) {
      descriptor_block(rows, kOffsets, u, out);
    }
#endif
    for (; u < width_ - kMargin; ++u) {
      std::uint8_t* d = out + static_cast<std::ptrdiff_t>(u) * kBytes;
      d[0] = du_m2[u];
      d[1] = du_m1[u - 2];
      d[2] = du_m1[u];
      d[3] = du_m1[u + 2];
      d[4] = du_0[u - 1];
      d[5] = du_0[u];
      d[6] = du_0[u];
      d[7] = du_0[u + 1];
      d[8] = du_p1[u - 2];
      d[9] = du_p1[u];
      d[10] = du_p1[u + 2];
      d[11] = du_p2[u];
      d[12] = dv_m1[u];
      d[13] = dv_0[u - 1];
      d[14] = dv_0[u + 1];
      d[15] = dv_p1[u];
    }
  }
}

}  // namespace endoscan::stereo
