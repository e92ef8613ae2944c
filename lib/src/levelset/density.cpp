// Per-particle SPH density ρ_i = Σ_j W(|x_i − x_j|; h) (spec eq. 14), in batches of queries.
#include "surfrec/levelset/density.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "surfrec/core/error.hpp"

namespace surfrec::levelset {

namespace {
/// Queries per neighbour-search call: bounds the neighbour list to a few tens of MB.
constexpr std::size_t batch_size = 65536;
}  // namespace

std::vector<float> compute_densities(std::span<const Vec3f> positions, const neighbors::NeighborSearch& search,
                                     const kernels::KernelTable& kernel, Context& ctx) {
  const std::size_t n = positions.size();
  if (n > 0 && !(kernel.support() > 0.0f))
    throw InvalidInput("densities: the kernel table is empty (support radius " + std::to_string(kernel.support()) +
                       ")");
  ctx.begin_stage("densities", n);
  std::vector<float> density(n, 0.0f);
  neighbors::NeighborList list;
  for (std::size_t first = 0; first < n; first += batch_size) {
    ctx.throw_if_cancelled();
    const std::size_t last = std::min(n, first + batch_size);
    search.query(first, last, list);
    if (list.size() != last - first)
      throw InvalidInput("densities: the neighbour search returned " + std::to_string(list.size()) + " lists for " +
                         std::to_string(last - first) + " particles");
    const auto count = static_cast<std::ptrdiff_t>(last - first);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t q = 0; q < count; ++q) {
      const auto uq = static_cast<std::size_t>(q);
      const Vec3f p = positions[first + uq];
      double sum = 0.0;
      for (std::uint64_t k = list.offsets[uq]; k < list.offsets[uq + 1]; ++k) {
        const Vec3f d = positions[list.indices[k]] - p;
        sum += kernel.value(squared_norm(d));
      }
      density[first + uq] = static_cast<float>(sum);
    }
    ctx.advance(last - first);
  }
  return density;
}

}  // namespace surfrec::levelset
