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

/// Bytes of neighbour indices per batch of queries.
constexpr std::uint64_t kBatchListBytes = std::uint64_t{32} << 20;

/// Mean neighbour count of a few particles spread over the set, one query each (a query of one
/// particle is at most the whole set: small).
double probe_mean_neighbors(std::size_t n, const neighbors::NeighborSearch& search) {
  neighbors::NeighborList list;
  const std::size_t probes = std::min<std::size_t>(n, 16);
  double total = 0;
  for (std::size_t k = 0; k < probes; ++k) {
    const std::size_t i = k * n / probes;
    search.query(i, i + 1, list);
    total += static_cast<double>(list.indices.size());
  }
  return probes ? total / static_cast<double>(probes) : 0;
}

}  // namespace

double check_mean_neighbors(std::size_t n, const neighbors::NeighborSearch& search, const kernels::KernelTable& kernel) {
  const double mean = probe_mean_neighbors(n, search);
  if (mean > kMaxMeanNeighbors)
    throw InvalidInput("the kernel support (radius " + std::to_string(kernel.support()) + ") holds about " +
                       std::to_string(static_cast<long long>(mean)) +
                       " particles on average, where an SPH fluid has 30 to 60: check particle_radius (is it in "
                       "the simulation's length unit?) and smoothing_length");
  return mean;
}

std::vector<float> compute_densities(std::span<const Vec3f> positions, const neighbors::NeighborSearch& search,
                                     const kernels::KernelTable& kernel, Context& ctx, MemoryBudget* budget) {
  const std::size_t n = positions.size();
  if (n > 0 && !(kernel.support() > 0.0f))
    throw InvalidInput("densities: the kernel table is empty (support radius " + std::to_string(kernel.support()) +
                       ")");
  ctx.begin_stage("densities", n);
  const double mean = check_mean_neighbors(n, search, kernel);
  // Lists of a batch: about `mean` indices a query, with room for local clusters of twice that.
  const auto per_query = static_cast<std::uint64_t>(2 * mean + 64) * sizeof(std::uint32_t) + sizeof(std::uint64_t);
  std::uint64_t list_bytes = kBatchListBytes;
  if (budget && budget->limit() != MemoryBudget::unlimited) {
    // Stay within the budget: a quarter of what is left, if that is less.
    const std::uint64_t left = budget->limit() > budget->in_use() ? budget->limit() - budget->in_use() : 0;
    list_bytes = std::min(list_bytes, left / 4);
  }
  const std::size_t batch_size = static_cast<std::size_t>(std::clamp<std::uint64_t>(list_bytes / per_query, 256, 65536));
  MemoryBudget::Reservation held;
  if (budget)
    held = budget->reserve(batch_size * per_query, "the neighbour lists of the densities",
                           "use a smaller smoothing_length or raise memory_budget_mb");
  std::vector<float> density(n, 0.0f);
  // In the search's own (spatial) order where it has one: the neighbours' positions are then near
  // in memory; the same terms in the same order either way.
  const std::span<const std::uint32_t> order = search.storage_order();
  const bool stored = order.size() == n && search.stored_positions().size() == n;
  const std::span<const Vec3f> at = stored ? search.stored_positions() : positions;
  neighbors::NeighborList list;
  for (std::size_t first = 0; first < n; first += batch_size) {
    ctx.throw_if_cancelled();
    const std::size_t last = std::min(n, first + batch_size);
    if (stored)
      search.query_stored(first, last, list);
    else
      search.query(first, last, list);
    if (list.size() != last - first)
      throw InvalidInput("densities: the neighbour search returned " + std::to_string(list.size()) + " lists for " +
                         std::to_string(last - first) + " particles");
    const auto count = static_cast<std::ptrdiff_t>(last - first);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t q = 0; q < count; ++q) {
      const auto uq = static_cast<std::size_t>(q);
      const Vec3f p = at[first + uq];
      double sum = 0.0;
      for (std::uint64_t k = list.offsets[uq]; k < list.offsets[uq + 1]; ++k) {
        const Vec3f d = at[list.indices[k]] - p;
        sum += kernel.value(squared_norm(d));
      }
      density[stored ? order[first + uq] : first + uq] = static_cast<float>(sum);
    }
    ctx.advance(last - first);
  }
  return density;
}

}  // namespace surfrec::levelset
