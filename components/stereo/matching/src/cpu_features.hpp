#pragma once
/// @file cpu_features.hpp
/// Run-time choice of the AVX2 kernels (internal to the matching library). The build has no
/// -march flag, so AVX2 functions carry their own target attribute and run only when the CPU
/// has the extension.

// ENDOSCAN_STEREO_NO_AVX2 builds only the SSE2 kernels (to check them on an AVX2 machine).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(ENDOSCAN_STEREO_NO_AVX2)
#define ENDOSCAN_STEREO_AVX2 1
#include <immintrin.h>
#endif

namespace endoscan::stereo {

#if defined(ENDOSCAN_STEREO_AVX2)
/// Whether this CPU runs AVX2 (asked once).
inline bool has_avx2() {
  static const bool kAvx2 = __builtin_cpu_supports("avx2") != 0;
  return kAvx2;
}
#endif

}  // namespace endoscan::stereo
