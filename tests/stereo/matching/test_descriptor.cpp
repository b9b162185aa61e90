// ELAS step 1: the 16-byte descriptor's layout, its SAD and texture.
#include "endoscan/stereo/descriptor_image.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>

namespace endoscan::stereo {
namespace {

/// A deterministic image with distinct gradients everywhere (no saturation at /4).
cv::Mat ramp_image() {
  cv::Mat image(16, 16, CV_8UC1);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      image.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>((u * u * 3 + v * 7 + u * v) % 256);
    }
  }
  return image;
}

/// Sobel written out from its kernels, independent of the implementation.
int sobel_u(const cv::Mat& im, int u, int v) {
  auto p = [&](int x, int y) { return static_cast<int>(im.at<std::uint8_t>(y, x)); };
  return p(u + 1, v - 1) - p(u - 1, v - 1) + 2 * (p(u + 1, v) - p(u - 1, v)) + p(u + 1, v + 1) -
         p(u - 1, v + 1);
}
int sobel_v(const cv::Mat& im, int u, int v) {
  auto p = [&](int x, int y) { return static_cast<int>(im.at<std::uint8_t>(y, x)); };
  return p(u - 1, v + 1) - p(u - 1, v - 1) + 2 * (p(u, v + 1) - p(u, v - 1)) + p(u + 1, v + 1) -
         p(u + 1, v - 1);
}
std::uint8_t byte(int response) {  // floor(response / 4) + 128, saturated
  return static_cast<std::uint8_t>(
      std::clamp(static_cast<int>(std::floor(response / 4.0)) + 128, 0, 255));
}

TEST(Descriptor, HoldsTheSixteenSobelBytesOfThePaperLayout) {
  const cv::Mat image = ramp_image();
  DescriptorImage descriptors;
  descriptors.compute(image);
  const int u = 7, v = 8;
  const std::array<std::array<int, 2>, 12> du_offsets{{{0, -2}, {-2, -1}, {0, -1}, {2, -1},
                                                       {-1, 0}, {0, 0}, {0, 0}, {1, 0},
                                                       {-2, 1}, {0, 1}, {2, 1}, {0, 2}}};
  const std::array<std::array<int, 2>, 4> dv_offsets{{{0, -1}, {-1, 0}, {1, 0}, {0, 1}}};
  std::array<std::uint8_t, 16> expected{};
  for (std::size_t i = 0; i < 12; ++i) {
    expected[i] = byte(sobel_u(image, u + du_offsets[i][0], v + du_offsets[i][1]));
  }
  for (std::size_t i = 0; i < 4; ++i) {
    expected[12 + i] = byte(sobel_v(image, u + dv_offsets[i][0], v + dv_offsets[i][1]));
  }
  const std::uint8_t* got = descriptors.at(u, v);
  for (std::size_t i = 0; i < 16; ++i) {
    EXPECT_EQ(static_cast<int>(got[i]), static_cast<int>(expected[i])) << "byte " << i;
  }
}

TEST(Descriptor, EveryPixelMatchesTheReferenceLayout) {
  // Wide enough for the vector paths (16-pixel blocks) and their scalar tails.
  cv::Mat image(23, 77, CV_8UC1);
  cv::RNG(11).fill(image, cv::RNG::UNIFORM, 0, 256);
  DescriptorImage descriptors;
  descriptors.compute(image, 2);
  const int du_offsets[12][2] = {{0, -2}, {-2, -1}, {0, -1}, {2, -1}, {-1, 0}, {0, 0},
                                 {0, 0},  {1, 0},   {-2, 1}, {0, 1},  {2, 1},  {0, 2}};
  const int dv_offsets[4][2] = {{0, -1}, {-1, 0}, {1, 0}, {0, 1}};
  const int m = DescriptorImage::kMargin;
  for (int v = m; v < image.rows - m; ++v) {
    for (int u = m; u < image.cols - m; ++u) {
      const std::uint8_t* got = descriptors.at(u, v);
      for (int i = 0; i < 12; ++i) {
        ASSERT_EQ(got[i], byte(sobel_u(image, u + du_offsets[i][0], v + du_offsets[i][1])))
            << "byte " << i << " at " << u << "," << v;
      }
      for (int i = 0; i < 4; ++i) {
        ASSERT_EQ(got[12 + i], byte(sobel_v(image, u + dv_offsets[i][0], v + dv_offsets[i][1])))
            << "byte " << 12 + i << " at " << u << "," << v;
      }
    }
  }
  EXPECT_EQ(descriptor_texture(descriptors.at(1, 1)), 16 * 128) << "no descriptor at the border";
}

TEST(Descriptor, KnownImageGivesTheExactBytes) {
  // A horizontal ramp of 10 grey levels per px: du = 8 * 10 = 80 -> 80/4 + 128 = 148, dv = 0.
  cv::Mat image(12, 12, CV_8UC1);
  for (int u = 0; u < 12; ++u) {
    image.col(u).setTo(10 * u);
  }
  DescriptorImage descriptors;
  descriptors.compute(image);
  const std::uint8_t* d = descriptors.at(5, 5);
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(d[i], 148) << "du byte " << i;
  }
  for (int i = 12; i < 16; ++i) {
    EXPECT_EQ(d[i], 128) << "dv byte " << i;
  }
  EXPECT_EQ(descriptor_texture(d), 12 * 20);
}

TEST(Descriptor, SobelSaturatesAtTheByteRange) {
  cv::Mat image(9, 9, CV_8UC1, cv::Scalar(0));
  image.colRange(5, 9).setTo(255);  // a step edge: du = 4 * 255 = 1020 -> 255 + 128, saturated
  DescriptorImage descriptors;
  descriptors.compute(image);
  EXPECT_EQ(descriptors.du_bytes().at<std::uint8_t>(4, 4), 255);
  EXPECT_EQ(descriptors.du_bytes().at<std::uint8_t>(4, 2), 128);
  image = 255 - image;
  descriptors.compute(image);
  EXPECT_EQ(descriptors.du_bytes().at<std::uint8_t>(4, 4), 0);
}

TEST(Descriptor, SadIsTheSumOfAbsoluteByteDifferences) {
  std::array<std::uint8_t, 16> a{}, b{};
  int expected = 0;
  for (std::size_t i = 0; i < 16; ++i) {
    a[i] = static_cast<std::uint8_t>(17 * i + 3);
    b[i] = static_cast<std::uint8_t>(255 - 13 * i);
    expected += std::abs(static_cast<int>(a[i]) - static_cast<int>(b[i]));
  }
  EXPECT_EQ(descriptor_sad(a.data(), b.data()), expected);
  EXPECT_EQ(descriptor_sad(b.data(), a.data()), expected);
  EXPECT_EQ(descriptor_sad(a.data(), a.data()), 0);
  std::array<std::uint8_t, 16> zeros{}, full{};
  full.fill(255);
  EXPECT_EQ(descriptor_sad(zeros.data(), full.data()), 16 * 255);
}

TEST(Descriptor, FlatImageHasNoTexture) {
  const cv::Mat image(10, 10, CV_8UC1, cv::Scalar(77));
  DescriptorImage descriptors;
  descriptors.compute(image);
  EXPECT_EQ(descriptor_texture(descriptors.at(4, 5)), 0);
}

TEST(Descriptor, ThreadBandsGiveTheSameBytes) {
  cv::Mat image(61, 47, CV_8UC1);
  cv::RNG(3).fill(image, cv::RNG::UNIFORM, 0, 256);
  DescriptorImage one, two;
  one.compute(image, 1);
  two.compute(image, 2);
  for (int v = DescriptorImage::kMargin; v < image.rows - DescriptorImage::kMargin; ++v) {
    for (int u = DescriptorImage::kMargin; u < image.cols - DescriptorImage::kMargin; ++u) {
      ASSERT_EQ(descriptor_sad(one.at(u, v), two.at(u, v)), 0) << u << "," << v;
    }
  }
}

}  // namespace
}  // namespace endoscan::stereo
