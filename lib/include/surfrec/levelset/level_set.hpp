#pragma once
/// \file
/// \brief The level-set interface: particles in, a field that yields its samples tile by tile out.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/sparse_grid.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

namespace surfrec::levelset {

/// \brief The kernel support 2h may span at most this many cube sizes (the block layout's limit;
/// the configuration checks it before anything is built).
inline constexpr double max_support_cubes = 64;

/// \brief Everything a level set may use, in absolute units.
struct LevelSetInput {
  std::span<const Vec3f> positions;
  const kernels::KernelTable* kernel = nullptr;       ///< support = smoothing radius
  const neighbors::NeighborSearch* search = nullptr;  ///< built over positions with radius = support
  float particle_radius = 0;
  float cube_size = 0;
  float iso_value = 0.6f;          ///< c of eq. 12 (used by level sets that have one)
  MemoryBudget* budget = nullptr;  ///< the reconstruction's budget (nullptr: unlimited)
  /// If set, called at most once by a level set that keeps its own copy of the positions, as soon
  /// as it no longer reads `positions` (nor `search`): the caller may then free them.
  std::function<void()> positions_done = nullptr;
  /// False if the caller will not ask for the particles' densities (LevelSetResult::densities,
  /// Field::particle_densities()): a level set may then drop what only they need.
  bool densities_wanted = true;
  /// True if the field will be read once, by the streamed extraction in slab order, and by nothing
  /// after it: the field may then give back particle data as Field::release_below() passes it.
  bool single_pass = false;
};

/// \brief Outputs of a level set: the field, and per-particle densities if it computes them.
struct LevelSetResult {
  std::unique_ptr<Field> field;
  /// Per particle, in input order, where evaluate() has them at hand (else Field::particle_densities()).
  std::vector<float> densities;
  /// Wall time of evaluate()'s own stages, in order (e.g. sorting, densities, classification).
  std::vector<std::pair<std::string, double>> timings;
};

/// \brief Turns particles into a Field (Φ > 0 inside, surface at Φ = 0).
/// One virtual call per frame; the loops inside work on plain arrays.
/// \ingroup levelset
class LevelSet {
 public:
  virtual ~LevelSet() = default;
  virtual std::string name() const = 0;
  /// \brief True if evaluate() needs `input.search`.
  virtual bool needs_neighbor_search() const = 0;
  /// \brief Prepares the field (sorting, densities, classification); samples are computed later,
  /// when an extractor asks for them. The field refers to `input.positions` and `*input.kernel`,
  /// which must outlive it.
  /// \throw InvalidInput for impossible inputs or an exceeded budget; Cancelled when ctx is cancelled.
  virtual LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const = 0;
};

/// \brief Every block of `field` evaluated into a SparseGrid (blocks that hold only the
/// background are left out). For tests and tools: it holds the whole grid at once.
SparseGrid materialize(const Field& field, Context& ctx = null_context());

/// \brief Registry: "sph" (spec eq. 12) and "zhu_bridson" (Zhu & Bridson 2005).
Registry<LevelSet>& level_set_registry();

}  // namespace surfrec::levelset
