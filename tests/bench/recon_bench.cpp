// Pipeline stages on damsmall frame 12 (r = 0.016, l = 2, c = 1, t = 0.6), as `surfrec frame` runs them.
#include <omp.h>

#include "bench_data.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/levelset/density.hpp"
#include "surfrec/recon/reconstruct.hpp"

namespace {

struct Frame12 {
  surfrec::ParticleSet particles;
  surfrec::config::Settings settings;
  surfrec::kernels::KernelTable table;
  bool ok = false;
  Frame12() {
    const auto file = surfrec::bench::data_dir() / "sph/damsmall/bgeo/ParticleData_Fluid_12.bgeo";
    if (!std::filesystem::exists(file)) return;
    particles = surfrec::io::read_particles(file);
    auto cfg = surfrec::config::default_config();
    cfg["particle_radius"] = 0.016;
    settings = surfrec::config::build_settings(cfg);
    table = settings.pipeline.kernel->make_table(settings.pipeline.params.smoothing_length);
    ok = true;
  }
  // Builds the neighbour search and returns the level set's input, as reconstruct_surface() does.
  surfrec::levelset::LevelSetInput level_set_input() {
    const auto& p = settings.pipeline;
    p.neighbor_search->build(particles.positions, table.support(), surfrec::null_context());
    return {particles.positions, &table, p.neighbor_search.get(), p.params.particle_radius, p.params.cube_size,
            p.params.iso_value};
  }
  static Frame12& get() {
    static Frame12 f;
    return f;
  }
};

void set_threads(benchmark::State& state) { omp_set_num_threads(static_cast<int>(state.range(0))); }

void BM_NeighborSearchBuild(benchmark::State& state) {
  auto& f = Frame12::get();
  if (!f.ok) return state.SkipWithError("shared data missing");
  set_threads(state);
  for (auto _ : state) f.settings.pipeline.neighbor_search->build(f.particles.positions, f.table.support(), surfrec::null_context());
}

void BM_Densities(benchmark::State& state) {
  auto& f = Frame12::get();
  if (!f.ok) return state.SkipWithError("shared data missing");
  set_threads(state);
  f.settings.pipeline.neighbor_search->build(f.particles.positions, f.table.support(), surfrec::null_context());
  for (auto _ : state) {
    auto rho = surfrec::levelset::compute_densities(f.particles.positions, *f.settings.pipeline.neighbor_search, f.table,
                                                    surfrec::null_context());
    benchmark::DoNotOptimize(rho.data());
  }
}

void BM_LevelSet(benchmark::State& state) {  // densities + splatting
  auto& f = Frame12::get();
  if (!f.ok) return state.SkipWithError("shared data missing");
  set_threads(state);
  const auto& p = f.settings.pipeline;
  const surfrec::levelset::LevelSetInput input = f.level_set_input();
  std::size_t blocks = 0;
  for (auto _ : state) blocks = surfrec::levelset::materialize(*p.level_set->evaluate(input, surfrec::null_context()).field).blocks().size();
  state.counters["blocks"] = static_cast<double>(blocks);
}

void BM_MarchingCubes(benchmark::State& state) {
  auto& f = Frame12::get();
  if (!f.ok) return state.SkipWithError("shared data missing");
  set_threads(state);
  const auto& p = f.settings.pipeline;
  const surfrec::levelset::LevelSetInput input = f.level_set_input();
  auto level = p.level_set->evaluate(input, surfrec::null_context());
  std::size_t triangles = 0;  // the splat streamed with the extraction, as reconstruct_surface() runs it
  for (auto _ : state) triangles = p.extractor->extract(*level.field, surfrec::null_context()).triangle_count();
  state.counters["triangles"] = static_cast<double>(triangles);
}

void BM_WholeFrame(benchmark::State& state) {
  auto& f = Frame12::get();
  if (!f.ok) return state.SkipWithError("shared data missing");
  set_threads(state);
  for (auto _ : state) {
    auto rec = surfrec::recon::reconstruct_surface(f.particles, f.settings.pipeline);
    benchmark::DoNotOptimize(rec.mesh.vertices.data());
  }
}

}  // namespace

BENCHMARK(BM_NeighborSearchBuild)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Densities)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LevelSet)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MarchingCubes)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WholeFrame)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
