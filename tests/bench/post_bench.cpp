// Post-processing steps on the ~700k-triangle surface of damsmall frame 12 (r = 0.016, l = 2,
// c = 0.5, t = 0.6), the reconstruction beside them for scale.
//   build/tests/bench/surfrec_bench --benchmark_filter=Post
// Built only with the OpenMesh post-processing module (SURFREC_HAVE_OPENMESH).
// Counters: triangles before/after, and memory: `base_mb` is the process's resident memory before
// the timed runs (particles, raw mesh and the copy being processed), `peak_mb` its peak during
// them. On Linux the peak is reset before the runs (/proc/self/clear_refs), so peak_mb − base_mb
// is what the step itself needs; elsewhere peaks only grow, so run one benchmark per process.
#if SURFREC_HAVE_OPENMESH
#include <omp.h>

#include <cstdio>

#include "bench_data.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/post/openmesh_steps.hpp"
#include "surfrec/recon/reconstruct.hpp"

namespace {

using nlohmann::json;

struct Frame12Fine {
  surfrec::ParticleSet particles;
  surfrec::config::Settings settings;
  surfrec::kernels::KernelTable table;
  surfrec::recon::Reconstruction raw;
  bool ok = false;
  Frame12Fine() {
    const auto file = surfrec::bench::data_dir() / "sph/damsmall/bgeo/ParticleData_Fluid_12.bgeo";
    if (!std::filesystem::exists(file)) return;
    surfrec::post::register_post_steps(surfrec::post::post_step_registry());
    particles = surfrec::io::read_particles(file);
    settings = surfrec::config::build_settings(config());
    table = settings.pipeline.kernel->make_table(settings.pipeline.params.smoothing_length);
    raw = surfrec::recon::reconstruct_surface(particles, settings.pipeline);
    ok = true;
  }
  static json config(json steps = json::array()) {
    auto cfg = surfrec::config::default_config();
    cfg["particle_radius"] = 0.016;
    cfg["cube_size"] = 0.5;
    cfg["postprocess"] = std::move(steps);
    return cfg;
  }
  mutable surfrec::ParticleView view;  ///< of `particles`, remade by input()
  surfrec::post::PostInput input() const {
    const auto& p = settings.pipeline.params;
    view = surfrec::ParticleView(particles);
    return {&view, raw.densities, &table, p.particle_radius, p.cube_size};
  }
  static Frame12Fine& get() {
    static Frame12Fine f;
    return f;
  }
};

double megabytes(std::uint64_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0); }

// Resets the process's peak resident memory to the current one (Linux; a no-op elsewhere).
void reset_peak_rss() {
#ifdef __linux__
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
#endif
}

// Times one post-processing step (given as a postprocess list entry) on a fresh copy of the raw mesh.
void run_step(benchmark::State& state, const json& step) {
  auto& f = Frame12Fine::get();
  if (!f.ok) return state.SkipWithError("shared data missing");
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const auto s = surfrec::config::build_settings(Frame12Fine::config(json::array({step})));
  const auto& post_step = *s.pipeline.post_steps.at(0);
  surfrec::TriangleMesh mesh = f.raw.mesh;
  const double base = megabytes(surfrec::platform::current_rss_bytes());
  reset_peak_rss();
  std::size_t after = 0;
  for (auto _ : state) {
    state.PauseTiming();
    mesh = f.raw.mesh;
    state.ResumeTiming();
    post_step.apply(mesh, f.input(), surfrec::null_context());
    after = mesh.triangle_count();
  }
  state.counters["tris_in"] = static_cast<double>(f.raw.mesh.triangle_count());
  state.counters["tris_out"] = static_cast<double>(after);
  state.counters["base_mb"] = base;
  state.counters["peak_mb"] = megabytes(surfrec::platform::peak_rss_bytes());
}

void BM_PostReconstructRaw(benchmark::State& state) {  // the reconstruction itself, for scale
  auto& f = Frame12Fine::get();
  if (!f.ok) return state.SkipWithError("shared data missing");
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const double base = megabytes(surfrec::platform::current_rss_bytes());
  reset_peak_rss();
  std::size_t triangles = 0;
  for (auto _ : state) triangles = surfrec::recon::reconstruct_surface(f.particles, f.settings.pipeline).mesh.triangle_count();
  state.counters["tris_out"] = static_cast<double>(triangles);
  state.counters["base_mb"] = base;
  state.counters["peak_mb"] = megabytes(surfrec::platform::peak_rss_bytes());
}

void BM_PostTaubin(benchmark::State& state) { run_step(state, {{"type", "taubin"}, {"params", {{"iterations", 10}}}}); }
void BM_PostTaubinWeighted(benchmark::State& state) {
  run_step(state, {{"type", "taubin"}, {"params", {{"iterations", 10}, {"weighting", "neighbor_count"}}}});
}
void BM_PostLaplacian(benchmark::State& state) { run_step(state, {{"type", "laplacian"}, {"params", {{"iterations", 10}}}}); }
void BM_PostDecimate(benchmark::State& state) { run_step(state, {{"type", "decimate"}, {"params", {{"ratio", 0.1}}}}); }
void BM_PostDecimateNoErrorBound(benchmark::State& state) {
  run_step(state, {{"type", "decimate"}, {"params", {{"ratio", 0.1}, {"max_error", 0}}}});
}
void BM_PostCleanup(benchmark::State& state) { run_step(state, {{"type", "cleanup"}, {"params", {{"min_volume", 1}}}}); }
void BM_PostTransferVelocity(benchmark::State& state) {
  run_step(state, {{"type", "transfer_attributes"}, {"params", {{"attributes", {"velocity"}}}}});
}

}  // namespace

BENCHMARK(BM_PostReconstructRaw)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PostTaubin)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PostTaubinWeighted)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PostLaplacian)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PostDecimate)->Arg(1)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_PostDecimateNoErrorBound)->Arg(1)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_PostCleanup)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PostTransferVelocity)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

#endif  // SURFREC_HAVE_OPENMESH
