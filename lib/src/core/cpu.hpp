#pragma once
// Processor features the hot loops choose their code by. Private header.
//
// SURFREC_AVX2 is defined where functions can be compiled for AVX2 with
// __attribute__((target("avx2"))) (GCC and Clang on x86-64); cpu_has_avx2() says whether the
// running processor has it.

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define SURFREC_AVX2 1
#include <immintrin.h>
#endif

namespace surfrec::detail {

/// True if AVX2 code can run here (checked once).
inline bool cpu_has_avx2() {
#ifdef SURFREC_AVX2
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

}  // namespace surfrec::detail
