#include "surfrec/recon/reconstruct.hpp"

#include "../core/parallel.hpp"

#include <algorithm>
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

// Runs the particle filter if one is on (stage "particle_filter"); returns the kept particles
// if it removed any, nothing otherwise (then the input is used as it is, without a copy).
std::optional<ParticleSet> apply_particle_filter(const ParticleView& particles, const ParticleFilterSettings& settings,
                                                 float support, ReconstructionStats& stats, Context& ctx) {
  stats.particle_filter.particles_in = particles.size();
  if (!settings.active()) return std::nullopt;
  const auto start = std::chrono::steady_clock::now();
  ctx.begin_stage("particle filter", 0);
  ParticleSelection selection = select_particles(particles.positions, settings, support, ctx);
  stats.particle_filter = std::move(selection.stats);
  std::optional<ParticleSet> kept;
  if (selection.kept.size() < particles.size()) kept = gather_particles(particles, selection.kept);
  stats.stages.push_back(
      {"particle_filter", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()});
  return kept;
}

// True if a post step or the volume output reads what `uses` asks about.
template <class Uses>
bool read_after_extraction(const Pipeline& pipeline, Uses&& uses) {
  return pipeline.keep_level_set || std::any_of(pipeline.post_steps.begin(), pipeline.post_steps.end(),
                                                [&](const auto& step) { return uses(*step); });
}
}  // namespace

Reconstruction reconstruct_surface(const ParticleView& input_particles, const Pipeline& pipeline, Context& ctx) {
  return reconstruct_surface(input_particles, pipeline, EarlyRelease{}, ctx);
}

Reconstruction reconstruct_surface(const ParticleView& input_particles, const Pipeline& pipeline,
                                   const EarlyRelease& release, Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  check_params(pipeline.params);
  if (input_particles.positions.empty()) throw InvalidInput("no particles to reconstruct");
  if (!pipeline.kernel || !pipeline.level_set || !pipeline.extractor ||
      (pipeline.level_set->needs_neighbor_search() && !pipeline.neighbor_search))
    throw InvalidInput("pipeline is missing a component");

  surfrec::detail::start_threads();
  Reconstruction out;
  ReconstructionStats& stats = out.stats;
  StageClock clock(stats);
  const ReconstructionParams& p = pipeline.params;
  const kernels::KernelTable table = pipeline.kernel->make_table(p.smoothing_length);
  out.filtered_particles = apply_particle_filter(input_particles, pipeline.particle_filter, table.support(), stats, ctx);
  const ParticleView filtered_view = out.filtered_particles ? ParticleView(*out.filtered_particles) : ParticleView();
  const ParticleView& particles = out.filtered_particles ? filtered_view : input_particles;
  stats.particles = particles.size();
  // Who frees the particles early: nobody if a later step reads them; else the caller at once if
  // the filter made a copy (only the copy is read), else the level set once it has its own.
  const bool release_particles =
      release.particles && !read_after_extraction(pipeline, [](const post::PostStep& s) { return s.uses_particles(); });
  if (release_particles && out.filtered_particles) release.particles();
  const bool released_by_level_set = release_particles && !out.filtered_particles;
  if (particles.positions.empty()) {
    stats.warnings.push_back("the particle filter removed all " + std::to_string(input_particles.size()) +
                             " particles; the mesh is empty");
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats.peak_rss_bytes = platform::peak_rss_bytes();
    return out;
  }

  MemoryBudget budget(p.memory_budget_bytes);
  levelset::LevelSetInput input;
  input.positions = particles.positions;
  input.kernel = &table;
  input.particle_radius = p.particle_radius;
  input.cube_size = p.cube_size;
  input.iso_value = p.iso_value;
  input.budget = &budget;
  if (released_by_level_set) input.positions_done = release.particles;
  const bool densities_read =
      !release.densities || read_after_extraction(pipeline, [](const post::PostStep& s) { return s.uses_densities(); });
  input.densities_wanted = densities_read;
  // Nothing but the extraction reads the field: it may give back particles as the slabs pass.
  input.single_pass = release.pages && !densities_read && !pipeline.keep_level_set;
  if (pipeline.level_set->needs_neighbor_search()) {
    clock.run("neighbor_search", [&] {
      ctx.begin_stage("neighbor search", 0);
      pipeline.neighbor_search->build(particles.positions, table.support(), ctx);
      return 0;
    });
    input.search = pipeline.neighbor_search.get();
  }
  const auto level_start = std::chrono::steady_clock::now();
  levelset::LevelSetResult level = pipeline.level_set->evaluate(input, ctx);
  const double level_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - level_start).count();
  const levelset::FieldStats field_stats = level.field->stats();
  if (level.timings.empty()) stats.stages.push_back({"level_set", level_seconds});
  for (const auto& [name, seconds] : level.timings) stats.stages.push_back({name, seconds});
  ExtractionStats extraction;
  out.mesh = pipeline.extractor->extract(*level.field, ctx, &budget, &extraction);
  stats.stages.push_back({"splat", extraction.evaluation_seconds});
  stats.stages.push_back({"extraction", extraction.polygonization_seconds});
  stats.grid_blocks = extraction.evaluated_blocks;
  stats.grid_bytes = extraction.peak_window_bytes;
  stats.field_blocks = field_stats.blocks;
  stats.proven_inside_blocks = field_stats.proven_inside;
  stats.proven_outside_blocks = field_stats.proven_outside;
  stats.surface_cell_blocks = extraction.cell_blocks;
  auto note_mesh = [&] {
    auto& s = stats.stages.back();
    s.vertices = out.mesh.vertex_count();
    s.triangles = out.mesh.triangle_count();
    s.peak_rss_bytes = platform::peak_rss_bytes();
  };
  note_mesh();
  if (pipeline.keep_level_set)
    out.level_set = clock.run("level_set_samples", [&] {
      ctx.begin_stage("level-set samples", 0);
      return std::make_shared<const levelset::SparseGrid>(levelset::materialize(*level.field, ctx));
    });
  if (!densities_read)
    level.densities.clear();
  else if (level.densities.empty())
    level.densities = level.field->particle_densities();
  level.field.reset();  // free the particle copies before post-processing
  out.densities = std::move(level.densities);
  // Released particles are gone: a step that reads them anyway finds none (and says so).
  post::PostInput post_input{released_by_level_set ? nullptr : &particles, out.densities, &table,
                             p.particle_radius, p.cube_size};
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
  stats.working_peak_bytes = budget.peak();
  return out;
}

}  // namespace surfrec::recon
