#include <algorithm>
#include <vector>

#include "../core/parallel.hpp"
#include "surfrec/levelset/level_set.hpp"

namespace surfrec::levelset {

SparseGrid materialize(const Field& field, Context& ctx) {
  const int B = field.block_size();
  const std::size_t points = static_cast<std::size_t>(B) * B * B;
  const auto& coords = field.blocks();
  std::vector<SparseGrid::Block> made(coords.size());
  const float background = field.background();
  ctx.begin_stage("level set", coords.size());
  surfrec::detail::parallel_for(
      static_cast<std::int64_t>(coords.size()), ctx, [&] { return std::vector<float>(points + Field::kPadding); },
      [&](std::vector<float>& scratch, std::int64_t b) {
        const auto i = static_cast<std::size_t>(b);
        field.evaluate(i, scratch.data());
        if (std::all_of(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(points),
                        [&](float v) { return v == background; }))
          return;
        made[i].coord = coords[i];
        made[i].values.assign(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(points));
      });
  made.erase(std::remove_if(made.begin(), made.end(), [](const SparseGrid::Block& b) { return b.values.empty(); }),
             made.end());
  SparseGrid grid(field.cube_size(), B, background);
  grid.set_blocks(std::move(made));
  return grid;
}

}  // namespace surfrec::levelset
