#pragma once
// A kernel table as (value, difference) pairs, for the splat loops that interpolate it eight
// samples at a time: one 64-bit gather per sample instead of two 32-bit ones. Private to the library.
#include <cstddef>
#include <vector>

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

}  // namespace surfrec::kernels::detail
