#pragma once
/// @file fast_round.hpp
/// Float to nearest int without a libm call (internal to the matching library).

#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace endoscan::stereo {

/// Nearest integer, ties to even (the CPU's default rounding mode); std::lround costs a call.
inline int round_to_int(float x) {
#if defined(__SSE2__)
  return _mm_cvtss_si32(_mm_set_ss(x));
#else
  return static_cast<int>(std::lrint(x));
#endif
}

}  // namespace endoscan::stereo
