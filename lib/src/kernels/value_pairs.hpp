#pragma once
// A kernel table as (value, difference) pairs, for the splat loops that interpolate it eight
// samples at a time: one 64-bit gather per sample instead of two 32-bit ones. Private to the library.
#include <cstddef>
#include <vector>

#include "../core/cpu.hpp"
#include "surfrec/kernels/kernel.hpp"

namespace surfrec::kernels::detail {

/// (T[j], T[j + 1] − T[j]) for j < n − 1 (the differences the scalar loops compute, in float), and
/// (0, 0) for the last sample.
inline std::vector<float> value_pairs(const KernelTable& kernel) {
  const float* t = kernel.samples();
  std::vector<float> pairs(2 * kernel.size(), 0.0f);
  for (std::size_t j = 0; j + 1 < kernel.size(); ++j) {
    pairs[2 * j] = t[j];
    pairs[2 * j + 1] = t[j + 1] - t[j];
  }
  return pairs;
}

#ifdef SURFREC_AVX2
/// For eight sample indices j (each below the table's last), T[j] and T[j + 1] − T[j] in lane order
/// from value_pairs(): lanes (0, 1, 4, 5) and (2, 3, 6, 7) gathered as 64-bit pairs, so that two
/// shuffles give the values and the differences in lane order. For AVX2 loops only.
__attribute__((target("avx2"))) inline void gather_value_pairs(const float* pairs, __m256i j, __m256& value,
                                                               __m256& difference) {
  const __m256i order = _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7);
  const auto* const as_pairs = reinterpret_cast<const double*>(pairs);
  const __m256d zero = _mm256_setzero_pd(), all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  const __m256i jp = _mm256_permutevar8x32_epi32(j, order);
  const __m256 lo = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, as_pairs, _mm256_castsi256_si128(jp), all, 8));
  const __m256 hi = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, as_pairs, _mm256_extracti128_si256(jp, 1), all, 8));
  value = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0));
  difference = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1));
}
#endif

}  // namespace surfrec::kernels::detail
