// Reading the 20 damsmall frames in each format (one iteration = all 20 frames).
#include "bench_data.hpp"

namespace {

void read_sequence(benchmark::State& state, const char* folder, const char* ext) {
  surfrec::bench::register_formats();
  const auto dir = surfrec::bench::data_dir() / "sph/damsmall" / folder;
  if (!std::filesystem::is_directory(dir)) {
    state.SkipWithError(("missing " + dir.string()).c_str());
    return;
  }
  std::size_t particles = 0, bytes = 0;
  for (int f = 1; f <= 20; ++f) bytes += std::filesystem::file_size(dir / ("ParticleData_Fluid_" + std::to_string(f) + ext));
  for (auto _ : state) {
    particles = 0;
    for (int f = 1; f <= 20; ++f) {
      const auto set = surfrec::io::read_particles(dir / ("ParticleData_Fluid_" + std::to_string(f) + ext));
      particles += set.size();
      benchmark::DoNotOptimize(set.positions.data());
    }
  }
  state.counters["particles"] = static_cast<double>(particles);
  state.counters["frames/s"] = benchmark::Counter(20.0, benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

void BM_ReadDamsmallBgeo(benchmark::State& state) { read_sequence(state, "bgeo", ".bgeo"); }
void BM_ReadDamsmallVtk(benchmark::State& state) { read_sequence(state, "vtk", ".vtk"); }

}  // namespace

BENCHMARK(BM_ReadDamsmallBgeo)->Unit(benchmark::kMillisecond);
#if SURFREC_HAVE_VTK
BENCHMARK(BM_ReadDamsmallVtk)->Unit(benchmark::kMillisecond);
#endif
