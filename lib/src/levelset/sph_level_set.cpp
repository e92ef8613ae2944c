// The SPH level set of spec eq. 12: Φ(x) = Σ_j W(x − x_j; h)/ρ_j − c, splatted particle → grid.
#include <algorithm>
#include <cstdint>

#include "../builtins.hpp"
#include "particle_blocks.hpp"
#include "splat_blocks.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/levelset/density.hpp"

namespace surfrec::levelset {
namespace {

class SphLevelSet final : public LevelSet {
 public:
  std::string name() const override { return "sph"; }
  bool needs_neighbor_search() const override { return true; }

  LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const override {
    if (!input.kernel || !input.search) throw InvalidInput("sph level set: kernel and neighbour search required");
    const kernels::KernelTable& kernel = *input.kernel;
    const float c = input.iso_value;
    LevelSetResult result;
    result.densities = compute_densities(input.positions, *input.search, kernel, ctx);

    const int B = detail::block_size_for(kernel.support(), input.cube_size);
    const detail::ParticleBlocks blocks(input.positions, input.cube_size, kernel.support(), B,
                                        input.memory_budget_bytes, sizeof(float), ctx);
    std::vector<float> volumes(blocks.order().size());
    for (std::size_t s = 0; s < volumes.size(); ++s) volumes[s] = 1.0f / result.densities[blocks.order()[s]];

    auto made = detail::splat_blocks(blocks, "level set", ctx, [&](const BlockCoord& coord, std::vector<float>& values) {
      std::fill(values.begin(), values.end(), 0.0f);
      bool reached = false;
      // Locals, so the compiler need not reload them after every store into the block.
      float* const out = values.data();
      const float* const table = kernel.samples();
      const float inverse_step = kernel.inverse_step();
      blocks.for_each_source_range(coord, [&](std::uint32_t first, std::uint32_t last) {
        for (std::uint32_t p = first; p < last; ++p) {
          const float v = volumes[p];
          bool hit = false;
          blocks.for_each_point_in_support(coord, p, [out, table, inverse_step, v, &hit](int index, float r2) {
            const float x = r2 * inverse_step;
            const auto i = static_cast<std::int32_t>(x);
            const float t = x - static_cast<float>(i);
            out[index] += v * (table[i] + t * (table[i + 1] - table[i]));
            hit = true;
          });
          reached = reached || hit;
        }
      });
      for (float& value : values) value -= c;
      return reached;
    });
    result.grid = SparseGrid(input.cube_size, B, -c);
    result.grid.set_blocks(std::move(made));
    return result;
  }
};

}  // namespace
}  // namespace surfrec::levelset

namespace surfrec::detail {
std::unique_ptr<levelset::LevelSet> make_sph_level_set(config::ParamReader&) {
  return std::make_unique<levelset::SphLevelSet>();
}
}  // namespace surfrec::detail
