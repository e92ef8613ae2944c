// Reading the 20 damsmall frames in each format (one iteration = all 20 frames); the legacy .vtk
// frames also through VTK's own reader, for comparison with surfrec's.
#include <functional>

#include "bench_data.hpp"
#if SURFREC_HAVE_VTK
#include "surfrec/io/vtk_reference_reader.hpp"
#endif

namespace {

using Reader = std::function<surfrec::ParticleSet(const std::filesystem::path&)>;

void read_sequence(benchmark::State& state, const char* folder, const char* ext, const Reader& read) {
  const auto dir = surfrec::bench::data_dir() / "sph/damsmall" / folder;
  if (!std::filesystem::is_directory(dir)) {
    state.SkipWithError(("missing " + dir.string()).c_str());
    return;
  }
  std::size_t particles = 0, bytes = 0;
  for (int f = 1; f <= 20; ++f)
    bytes += std::filesystem::file_size(dir / ("ParticleData_Fluid_" + std::to_string(f) + ext));
  for (auto _ : state) {
    particles = 0;
    for (int f = 1; f <= 20; ++f) {
      const auto set = read(dir / ("ParticleData_Fluid_" + std::to_string(f) + ext));
      particles += set.size();
      benchmark::DoNotOptimize(set.positions.data());
    }
  }
  state.counters["particles"] = static_cast<double>(particles);
  state.counters["frames/s"] = benchmark::Counter(20.0, benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

surfrec::ParticleSet read_with_surfrec(const std::filesystem::path& path) {
  return surfrec::io::read_particles(path);
}

void BM_ReadDamsmallBgeo(benchmark::State& state) {
  read_sequence(state, "bgeo", ".bgeo", read_with_surfrec);
}
void BM_ReadDamsmallVtk(benchmark::State& state) {
  read_sequence(state, "vtk", ".vtk", read_with_surfrec);
}
#if SURFREC_HAVE_VTK
void BM_ReadDamsmallVtkWithVtk(benchmark::State& state) {
  read_sequence(state, "vtk", ".vtk",
                [](const std::filesystem::path& p) { return surfrec::io::detail::read_particles_with_vtk(p); });
}
#endif

}  // namespace

BENCHMARK(BM_ReadDamsmallBgeo)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadDamsmallVtk)->Unit(benchmark::kMillisecond);
#if SURFREC_HAVE_VTK
BENCHMARK(BM_ReadDamsmallVtkWithVtk)->Unit(benchmark::kMillisecond);
#endif
