#pragma once
// Runs a per-block splatting function over all candidate blocks in parallel, in chunks so that
// progress is reported and cancellation is honoured from the calling thread.

#include <algorithm>
#include <vector>

#include "particle_blocks.hpp"
#include "../core/parallel.hpp"
#include "surfrec/core/context.hpp"

namespace surfrec::levelset::detail {

/// Floats after a block's B³ values in the scratch handed to fill: room for 8-wide row stores.
inline constexpr std::size_t kScratchPadding = 16;

/// fill(block_coord, values) fills one block's B³ values (values.size() is B³ + kScratchPadding;
/// the padding is not kept) and returns false if no particle reached it.
template <class Fill>
std::vector<SparseGrid::Block> splat_blocks(const ParticleBlocks& blocks, const char* stage, Context& ctx,
                                            const Fill& fill) {
  const auto& candidates = blocks.candidates();
  const auto n = static_cast<std::int64_t>(candidates.size());
  const std::size_t points = static_cast<std::size_t>(blocks.block_size()) * blocks.block_size() * blocks.block_size();
  std::vector<SparseGrid::Block> made(static_cast<std::size_t>(n));
  ctx.begin_stage(stage, static_cast<std::uint64_t>(n));
  surfrec::detail::parallel_for(
      n, ctx, [&] { return std::vector<float>(points + kScratchPadding); },  // scratch: most candidates are never reached
      [&](std::vector<float>& scratch, std::int64_t b) {
        const BlockCoord coord = candidates[static_cast<std::size_t>(b)];
        if (!fill(coord, scratch)) return;
        SparseGrid::Block& block = made[static_cast<std::size_t>(b)];
        block.coord = coord;
        block.values.assign(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(points));
      });
  std::vector<SparseGrid::Block> out;
  for (auto& b : made)
    if (!b.values.empty()) out.push_back(std::move(b));
  return out;
}

}  // namespace surfrec::levelset::detail
