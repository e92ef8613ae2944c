#include "surfrec/recon/reconstruct.hpp"

#include <chrono>
#include <cmath>

#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"

namespace surfrec::recon {

namespace {
class StageClock {
 public:
  explicit StageClock(ReconstructionStats& stats) : stats_(stats) {}
  template <class F>
  auto run(const std::string& name, F&& f) {
    const auto start = std::chrono::steady_clock::now();
    auto result = f();
    stats_.stages.push_back({name, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()});
    return result;
  }

 private:
  ReconstructionStats& stats_;
};

void check_params(const ReconstructionParams& p) {
  auto positive = [](float v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidInput(std::string(name) + " must be positive and finite");
  };
  positive(p.particle_radius, "particle radius");
  positive(p.smoothing_length, "smoothing length");
  positive(p.cube_size, "cube size");
  if (!(p.iso_value > 0 && p.iso_value < 1)) throw InvalidInput("iso value must lie in (0, 1)");
}
}  // namespace

Reconstruction reconstruct_surface(const ParticleSet& particles, const Pipeline& pipeline, Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  check_params(pipeline.params);
  if (particles.positions.empty()) throw InvalidInput("no particles to reconstruct");
  if (!pipeline.kernel || !pipeline.level_set || !pipeline.extractor ||
      (pipeline.level_set->needs_neighbor_search() && !pipeline.neighbor_search))
    throw InvalidInput("pipeline is missing a component");

  Reconstruction out;
  ReconstructionStats& stats = out.stats;
  stats.particles = particles.size();
  StageClock clock(stats);
  const ReconstructionParams& p = pipeline.params;
  const kernels::KernelTable table = pipeline.kernel->make_table(p.smoothing_length);

  levelset::LevelSetInput input;
  input.positions = particles.positions;
  input.kernel = &table;
  input.particle_radius = p.particle_radius;
  input.cube_size = p.cube_size;
  input.iso_value = p.iso_value;
  input.memory_budget_bytes = p.memory_budget_bytes;
  if (pipeline.level_set->needs_neighbor_search()) {
    clock.run("neighbor_search", [&] {
      ctx.begin_stage("neighbor search", 0);
      pipeline.neighbor_search->build(particles.positions, table.support(), ctx);
      return 0;
    });
    input.search = pipeline.neighbor_search.get();
  }
  levelset::LevelSetResult level = clock.run("level_set", [&] { return pipeline.level_set->evaluate(input, ctx); });
  // Only the narrow band around the surface is kept for extraction.
  level.grid.drop_deep_interior();
  stats.grid_blocks = level.grid.blocks().size();
  stats.grid_bytes = level.grid.memory_bytes();
  const levelset::SparseGrid grid = std::move(level.grid);
  level.grid = levelset::SparseGrid();  // free the samples before post-processing
  out.mesh = clock.run("extraction", [&] { return pipeline.extractor->extract(grid, ctx); });
  auto note_mesh = [&] {
    auto& s = stats.stages.back();
    s.vertices = out.mesh.vertex_count();
    s.triangles = out.mesh.triangle_count();
    s.peak_rss_bytes = platform::peak_rss_bytes();
  };
  note_mesh();
  out.densities = std::move(level.densities);
  post::PostInput post_input{&particles, out.densities, &table, p.particle_radius, p.cube_size};
  for (const auto& step : pipeline.post_steps) {
    clock.run(("post:" + step->name()).c_str(), [&] {
      ctx.begin_stage(step->name(), 0);
      step->apply(out.mesh, post_input, ctx);
      return 0;
    });
    note_mesh();
  }
  stats.vertices = out.mesh.vertex_count();
  stats.triangles = out.mesh.triangle_count();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.peak_rss_bytes = platform::peak_rss_bytes();
  return out;
}

}  // namespace surfrec::recon
