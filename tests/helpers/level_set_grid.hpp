#pragma once
// A configuration's level set over some particles, evaluated and materialised, for tests that
// compare its samples with a direct evaluation.
#include <memory>
#include <span>

#include <nlohmann/json.hpp>

#include "surfrec/config/config.hpp"
#include "surfrec/levelset/level_set.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::test {

/// The pipeline of a configuration, the kernel table its level set read, the result and every
/// block's samples. Held behind a pointer: the field refers to the table and the search.
struct EvaluatedLevelSet {
  config::Settings settings;
  kernels::KernelTable table;
  levelset::LevelSetResult result;
  levelset::SparseGrid grid;
};

/// Evaluates the level set of `config` (a full configuration) over `positions` (kept alive by the
/// caller), the neighbour search built with the kernel's support.
inline std::unique_ptr<EvaluatedLevelSet> evaluate_level_set(std::span<const Vec3f> positions,
                                                             const nlohmann::json& config) {
  auto e = std::make_unique<EvaluatedLevelSet>();
  e->settings = config::build_settings(config);
  const auto& p = e->settings.pipeline;
  e->table = p.kernel->make_table(p.params.smoothing_length);
  p.neighbor_search->build(positions, e->table.support(), null_context());
  const levelset::LevelSetInput input{positions, &e->table, p.neighbor_search.get(),
                                      static_cast<float>(p.params.particle_radius), p.params.cube_size,
                                      p.params.iso_value};
  e->result = p.level_set->evaluate(input, null_context());
  e->grid = levelset::materialize(*e->result.field);
  return e;
}

}  // namespace surfrec::test
