#pragma once
// Runs a per-block splatting function over all candidate blocks in parallel, in chunks so that
// progress is reported and cancellation is honoured from the calling thread.

#include <algorithm>
#include <vector>

#include "particle_blocks.hpp"
#include "surfrec/core/context.hpp"

namespace surfrec::levelset::detail {

/// fill(block_coord, values) fills one block's B³ values and returns false if no particle reached it.
template <class Fill>
std::vector<SparseGrid::Block> splat_blocks(const ParticleBlocks& blocks, const char* stage, Context& ctx,
                                            const Fill& fill) {
  const auto& candidates = blocks.candidates();
  const auto n = static_cast<std::int64_t>(candidates.size());
  const std::size_t points = static_cast<std::size_t>(blocks.block_size()) * blocks.block_size() * blocks.block_size();
  std::vector<SparseGrid::Block> out;
  ctx.begin_stage(stage, static_cast<std::uint64_t>(n));
  constexpr std::int64_t chunk = 512;
  for (std::int64_t first = 0; first < n; first += chunk) {
    ctx.throw_if_cancelled();
    const std::int64_t last = std::min(n, first + chunk);
    std::vector<SparseGrid::Block> made(static_cast<std::size_t>(last - first));
#pragma omp parallel for schedule(dynamic, 4)
    for (std::int64_t b = first; b < last; ++b) {
      SparseGrid::Block block;
      block.coord = candidates[static_cast<std::size_t>(b)];
      block.values.resize(points);
      if (fill(block.coord, block.values)) made[static_cast<std::size_t>(b - first)] = std::move(block);
    }
    for (auto& b : made)
      if (!b.values.empty()) out.push_back(std::move(b));
    ctx.advance(static_cast<std::uint64_t>(last - first));
  }
  return out;
}

}  // namespace surfrec::levelset::detail
