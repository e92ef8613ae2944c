#pragma once
/// \file
/// \brief The level-set interface: particles in, a sparse scalar grid out.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/sparse_grid.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

namespace surfrec::levelset {

/// \brief Everything a level set may use, in absolute units.
struct LevelSetInput {
  std::span<const Vec3f> positions;
  const kernels::KernelTable* kernel = nullptr;       ///< support = smoothing radius
  const neighbors::NeighborSearch* search = nullptr;  ///< built over positions with radius = support
  float particle_radius = 0;
  float cube_size = 0;
  float iso_value = 0.6f;  ///< c of eq. 12 (used by level sets that have one)
  std::uint64_t memory_budget_bytes = std::uint64_t{4} << 30;  ///< refuse grids larger than this
};

/// \brief Outputs besides the grid, for statistics and the viewer.
struct LevelSetResult {
  SparseGrid grid;
  std::vector<float> densities;  ///< per particle, if the level set computes them
};

/// \brief Turns particles into Φ on a sparse grid (Φ > 0 inside, surface at Φ = 0).
/// One virtual call per frame; the loops inside work on plain arrays.
/// \ingroup levelset
class LevelSet {
 public:
  virtual ~LevelSet() = default;
  virtual std::string name() const = 0;
  /// \brief True if evaluate() needs `input.search`.
  virtual bool needs_neighbor_search() const = 0;
  /// \throw InvalidInput for impossible inputs; Cancelled when ctx is cancelled.
  virtual LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const = 0;
};

/// \brief Registry: "sph" (spec eq. 12) and "zhu_bridson" (Zhu & Bridson 2005).
Registry<LevelSet>& level_set_registry();

}  // namespace surfrec::levelset
